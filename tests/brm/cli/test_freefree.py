"""``python -m brm_dyn freefree`` and the file route into the dynamics: a set exported as
OP4 / DMIG / .mat and imported again gives the same free-free roots over α; the thesis
collection gives Figure 17's seven real roots; bad input exits 2 with one line."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from brm.__main__ import main
from brm_dyn.freefree.eigen import damped_free_free_roots, default_alpha_grid
from brm_dyn.freefree.fe_case import N_RIGID, fe_free_free, fe_system
from brm_dyn.freefree.thesis_case import thesis_free_free
from modal_data import effective_mass_fraction, write_collection, write_modal_set
from modal_data.formats import export, read_set
from modal_data.formats._pyyeti import pyyeti_module
from modal_data.formats.craig_bampton import DofLayout, craig_bampton
from modal_data.thesis_sets import THESIS_DESCRIPTION, thesis_modal_sets
from tests.fixtures.trusses import as_beam_set
from tests.fault_injection import drive
from tests.fixtures.extras import needs_pyyeti

REPO = Path(__file__).resolve().parents[3]
FIGURE17_REAL_RAD_S = (6.947, 8.349, 11.374, 13.737, 17.299, 17.426, 26.411)
ALPHA = default_alpha_grid(13)


@pytest.fixture(scope="module")
def files(tmp_path_factory, truss_sets):
    d = tmp_path_factory.mktemp("sets")
    writable = {b: as_beam_set(s) for b, s in truss_sets.items()}
    out = {"json": {b: write_modal_set(d, s) for b, s in writable.items()}}
    for fmt in ("op4", "dmig", "mat"):
        paths = {b: export(s, fmt, d) for b, s in truss_sets.items()}
        out[fmt] = {b: p[0] for b, p in paths.items()}
        if fmt == "op4":
            out["binary.op4"] = {b: p[1] for b, p in paths.items()}
    return out


@pytest.fixture(scope="module")
def layout_file(tmp_path_factory, truss_layout):
    t, r = truss_layout.transmitter, truss_layout.receiver
    text = "\n".join(f"[{b}]\norigin_m = {p.origin_m.tolist()}\nattachment_m = {p.attachment_m.tolist()}"
                     for b, p in (("transmitter", t), ("receiver", r)))
    path = tmp_path_factory.mktemp("layout") / "truss.toml"
    path.write_text(f"com_tolerance_m = {truss_layout.com_tolerance_m}\n" + text + "\n")
    return path


@needs_pyyeti
@pytest.mark.parametrize("fmt", ["op4", "binary.op4", "dmig", "mat"])
def test_export_import_gives_same_free_free_roots(files, truss_sets, truss_layout, fmt):
    ours = fe_free_free(truss_sets, truss_layout, ALPHA)
    back = {b: read_set(files[fmt][b], body=b, units="SI") for b in truss_sets}
    theirs = fe_free_free(back, truss_layout, ALPHA)
    np.testing.assert_allclose(theirs.omega_rad_s.real, ours.omega_rad_s.real, rtol=1e-9)


def _cli(tmp_path, *args) -> int:
    return main(["freefree", *map(str, args), "--out", str(tmp_path)])


@needs_pyyeti
@pytest.mark.parametrize("fmt", ["json", "op4", "mat"])
def test_cli_matches_in_memory_solve(files, truss_sets, truss_layout, layout_file, tmp_path, fmt):
    rc = _cli(tmp_path, "--transmitter", files[fmt]["transmitter"], "--receiver", files[fmt]["receiver"],
              "--layout", layout_file, "--alpha-points", 13, "--units", "SI")
    assert rc == 0
    label = "beam" if fmt == "json" else "craig_bampton"
    table = pd.read_csv(tmp_path / f"freefree_{label}.csv")
    ours = fe_free_free(truss_sets, truss_layout, ALPHA).frequencies_hz.real
    cols = [c for c in table.columns if c.endswith("_hz")]
    np.testing.assert_allclose(table[cols].to_numpy(float), ours, rtol=1e-8)
    assert (tmp_path / f"freefree_{label}.png").stat().st_size > 0
    assert "PASS" in (tmp_path / f"freefree_{label}.md").read_text()


def test_cli_damping_ratio_writes_the_damped_roots(files, truss_sets, truss_layout, layout_file, tmp_path, capsys):
    args = ("--transmitter", files["json"]["transmitter"], "--receiver", files["json"]["receiver"], "--layout",
            layout_file, "--alpha-points", 13)
    assert _cli(tmp_path, *args, "--damping-ratio", 0.005) == 0
    table = pd.read_csv(tmp_path / "freefree_beam_damped.csv")
    _, M, K, _ = fe_system(truss_sets, truss_layout, ALPHA)
    ours = damped_free_free_roots(M, K, N_RIGID, ALPHA, 0.005)
    cols = [c for c in table.columns if c.startswith("f") and c.endswith("_hz")]
    np.testing.assert_allclose(table[cols].to_numpy(float), ours.natural_hz, rtol=1e-12)
    assert (table["modal_damping_ratio"] == 0.005).all()
    assert _cli(tmp_path, *args, "--damping-ratio", 1.5) == 2
    assert "--damping-ratio = 1.5 is not allowed" in capsys.readouterr().err


def test_cli_on_thesis_collection_gives_figure17(tmp_path):
    coll = write_collection(tmp_path / "thesis.json", THESIS_DESCRIPTION, thesis_modal_sets())
    assert _cli(tmp_path / "out", "--transmitter", coll, "--receiver", coll, "--alpha-points", 1) == 0
    row = pd.read_csv(tmp_path / "out" / "freefree_thesis.csv").iloc[0]
    cells = [str(row[f"f{k}_hz"]) for k in range(1, 11)]
    real = [2 * np.pi * float(c) for c in cells if not c.endswith("j")]
    assert sum(c.endswith("j") for c in cells) == 3
    np.testing.assert_allclose(real, FIGURE17_REAL_RAD_S, atol=2e-3)  # printed to 3 decimals, layout not given
    ours = thesis_free_free([0.0]).omega_rad_s[0]  # the in-memory thesis case, to the CSV's 9 digits
    np.testing.assert_allclose(real, ours[ours.imag == 0].real, rtol=1e-8)


@needs_pyyeti
def test_cli_bad_inputs_exit_2_with_one_line(files, tmp_path, capsys):
    t = files["op4"]["transmitter"]
    cases = [(["--transmitter", tmp_path / "none.json", "--receiver", t], "does not exist"),
             (["--transmitter", t, "--receiver", files["op4"]["receiver"]], "units: missing"),
             (["--transmitter", files["json"]["transmitter"], "--receiver", files["json"]["receiver"],
               "--alpha-points", 0], "n_alpha"),
             (["--transmitter", files["json"]["receiver"], "--receiver", files["json"]["transmitter"]],
              "given as --transmitter holds the set 'receiver.beam'")]
    for args, text in cases:
        assert _cli(tmp_path, *args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("brm_dyn freefree: error: ") and text in err[0], err


@needs_pyyeti
@pytest.mark.parametrize("text, missing", [
    ("$ a punch with no matrices\nGRID           1               0.0     0.0     0.0\n", "has no DMIG entries"),
    ("DMIG    KAAX           0       6       2       0\n", "no DMIG MAAX in the file (found: KAAX)")])
def test_cli_dmig_without_the_matrices_exits_2(files, tmp_path, text, missing):
    pch = tmp_path / "empty.pch"
    pch.write_text(text)
    out = tmp_path / "not" / "yet"
    # a child process (forked from the fault-injection zygote): its whole stderr is the one line
    r = drive("brm.__main__", ["freefree", "--transmitter", pch, "--receiver", files["dmig"]["receiver"], "--out", out])
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and str(pch) in err[0] and missing in err[0], r.stderr
    assert "MAAX (mass) and KAAX (stiffness)" in err[0]


def test_cli_subprocess_help_and_usage_error():
    r = subprocess.run([sys.executable, "-m", "brm_dyn", "freefree", "--help"], cwd=REPO, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0 and "--transmitter" in r.stdout and "--alpha-points" in r.stdout
    r = subprocess.run([sys.executable, "-m", "brm_dyn", "freefree"], cwd=REPO, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr


def _nastran_op4(tmp_path, s, layout, binary):
    """An OP4 as NASTRAN writes a Craig-Bampton a-set: MAA, KAA only (no DOFTAB, no POINTA), rows
    in ascending id order — written by pyyeti, not by us."""
    cb = craig_bampton(s, layout=layout)
    order = np.lexsort((cb.dof_table[:, 1], cb.dof_table[:, 0]))  # by id, then component
    path = tmp_path / f"{s.body}.nastran.op4"
    pyyeti_module("nastran.op4").write(str(path), {n: m[np.ix_(order, order)] for n, m in
                                                   (("MAA", cb.mass), ("KAA", cb.stiffness))}, binary=binary)
    return path


@needs_pyyeti
@pytest.mark.parametrize("grid, spoint, binary", [(1, 1001, False), (5000, 101, True)])
def test_nastran_op4_without_doftab_round_trips(truss_sets, truss_layout, tmp_path, grid, spoint, binary):
    layout = DofLayout(interface_grid=grid, spoint_start=spoint)
    paths = {b: _nastran_op4(tmp_path, s, layout, binary) for b, s in truss_sets.items()}
    point = {b: truss_layout.placement(b).attachment_m for b in truss_sets}
    back = {b: read_set(p, body=b, units="SI", point_a=point[b], dof_layout=layout) for b, p in paths.items()}
    ours = fe_free_free(truss_sets, truss_layout, ALPHA).omega_rad_s
    theirs = fe_free_free(back, truss_layout, ALPHA).omega_rad_s
    np.testing.assert_allclose(theirs.real, ours.real, rtol=1e-9)
    assert all(s.provenance["interface_grid"] == grid for s in back.values())


@needs_pyyeti
def test_cli_nastran_op4_takes_the_layout_from_options_or_a_pch(truss_sets, truss_layout, layout_file, tmp_path,
                                                                  capsys):
    paths = {b: _nastran_op4(tmp_path, s, DofLayout(5000, 101), True) for b, s in truss_sets.items()}
    common = ["--transmitter", paths["transmitter"], "--receiver", paths["receiver"], "--layout", layout_file,
              "--alpha-points", 13, "--units", "SI"]
    assert _cli(tmp_path / "none", *common) == 2  # no DOFTAB and no layout: refused, naming the options
    err = capsys.readouterr().err
    assert "op4.dof_table: missing" in err and "--interface-grid N" in err and "--dof-layout" in err
    assert _cli(tmp_path / "a", *common, "--interface-grid", 5000, "--spoint-start", 101) == 0
    # the same DOF order stated by an external superelement's .pch (its EXTRN)
    ms = dataclasses.replace(truss_sets["transmitter"], name="transmitter.beam", model="beam",
                             effective_mass_fraction=effective_mass_fraction(truss_sets["transmitter"].M_AE,
                                                                              truss_sets["transmitter"].M_AR))
    pch = next(p for p in export(ms, "extse", tmp_path, layout=DofLayout(5000, 101)) if p.suffix == ".pch")
    for b, p in paths.items():  # the OP4 rows in EXTRN order (A first), as that .pch says
        cb = craig_bampton(truss_sets[b], layout=DofLayout(5000, 101))
        pyyeti_module("nastran.op4").write(str(p), {"MAA": cb.mass, "KAA": cb.stiffness})
    assert _cli(tmp_path / "b", *common, "--dof-layout", pch) == 0
    a, b = (pd.read_csv(tmp_path / d / "freefree_craig_bampton.csv") for d in ("a", "b"))
    ours = fe_free_free(truss_sets, truss_layout, ALPHA).frequencies_hz.real
    cols = [c for c in a.columns if c.endswith("_hz")]
    np.testing.assert_allclose(a[cols].to_numpy(float), ours, rtol=1e-8)  # the CSV's 9 digits
    np.testing.assert_allclose(b[cols].to_numpy(float), ours, rtol=1e-8)
    assert _cli(tmp_path / "c", *common, "--interface-grid", 5000, "--spoint-start", 5000) == 2
    assert "--spoint-start" in capsys.readouterr().err


@pytest.fixture
def thesis_json(tmp_path):
    return write_collection(tmp_path / "thesis.json", THESIS_DESCRIPTION, thesis_modal_sets())


def test_outputs_replaced_whole_under_the_lock(tmp_path, thesis_json, capsys):
    """Issue 22 item 4: the three files were replaced one by one, a killed run's .freefree.*
    draft stayed, and freefree took no lock."""
    from brm_kernel.atomic import exclusive_lock
    from tests.fault_injection import check_one_transaction
    base = ["freefree", "--transmitter", str(thesis_json), "--receiver", str(thesis_json)]
    out = tmp_path / "o"
    check_one_transaction(main, "brm.__main__", out, [*base, "--alpha-points", "3"],
                          [*base, "--alpha-points", "5"], [f"freefree_thesis.{s}" for s in ("csv", "md")])
    capsys.readouterr()
    with exclusive_lock(out):
        assert main([*base, "--out", str(out)]) == 2
    assert "is in use by pid" in capsys.readouterr().err
