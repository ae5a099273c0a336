"""The main job end to end (pipeline.py): output files, physical numbers in them, exit codes,
determinism and the frequency scale S.

One full coarse run (all three models, 181 angles) is shared by the module; the determinism and
S tests use three small runs (beam + shell, 11 angles); the exit-1 test one beam-only run.
Frequencies in Hz unless a column says rad/s.
"""

import dataclasses
import html
import math
import re
import subprocess
import sys
from pathlib import Path

import meshio
import numpy as np
import pandas as pd
import pytest

import fem.model
import pipeline
from tests.fixtures.extras import every_format_option
from tests.fixtures.outputs import without_wall_time
from brm.cli import run as run_command
from brm.__main__ import main as brm_dyn_main
from fem.body import preset
from fem.calculix_check import ccx_available
from modal_data import read_collection, read_modal_set
from modal_data.formats import read_set

REPO = Path(pipeline.__file__).resolve().parent
MODELS = ("beam", "shell", "solid")
BODIES = ("transmitter", "receiver")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
OPTIONS = ("--out", "--config", "--models", "--mesh", "--n-modes", "--attachment", "--alpha-points",
           "--frequency-scale", "--export", "--no-truth", "--quiet")
# the small runs check files, identity and scaling: the studies are left out (the coarse run has them)
SMALL = ["--models", "beam,shell", "--mesh", "coarse", "--alpha-points", "11", "--quiet", "--skip", "control,truth"]
# Figure 17 with coupling, the seven real roots (rad/s, α = 0) the thesis prints.
FIGURE17_REAL_RAD_S = (6.947, 8.349, 11.374, 13.737, 17.299, 17.426, 26.411)
DENSITY_RATIO = 233.23 / 100.01  # transmitter / receiver (Figure 11)


def _run(out: Path, *args) -> int:
    return pipeline.main(["--out", str(out), *args])


@pytest.fixture(scope="module")
def coarse(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("coarse")
    assert _run(out, "--mesh", "coarse", "--quiet") == 0
    return out


@pytest.fixture(scope="module")
def small_runs(tmp_path_factory) -> dict:
    """Two identical beam+shell runs (the first also exports every format this install writes) and one with S = 0.1:
    {"a", "b", "s01"} → output dir."""
    runs = {}
    for key, extra in (("a", ["--export", every_format_option()]), ("b", []), ("s01", ["--frequency-scale", "0.1"])):
        runs[key] = tmp_path_factory.mktemp(f"small_{key}")
        assert _run(runs[key], *SMALL, *extra) == 0
    return runs


def _csv(out: Path, name: str) -> pd.DataFrame:
    return pd.read_csv(out / "report" / f"{name}.csv")


def _freefree_hz(out: Path, model: str) -> np.ndarray:
    df = _csv(out, f"freefree_{model}")
    cols = [c for c in df.columns if c.startswith("f") and c.endswith("_hz")]
    return df[cols].to_numpy(dtype=float)  # fails if an imaginary root ("…j") is present


# ---------------------------------------------------------------------------------- files


def test_every_modal_file_is_written(coarse):
    modal = coarse / "modal"
    for body in BODIES:
        for model in MODELS:
            for ext in ("json", "npz", "vtu", "csv"):
                assert (modal / f"{body}.{model}.{ext}").is_file(), f"{body}.{model}.{ext}"
    thesis = read_collection(modal / "thesis.json")  # checksums of both members verified
    assert {s.body for s in thesis.values()} == set(BODIES)
    assert all(s.source == "thesis" and s.n_modes == 5 for s in thesis.values())


def test_every_report_file_is_written(coarse):
    rep = coarse / "report"
    csvs = ["modes_vs_nastran", "attachment_fit_modes", "attachment_fit_sensitivity", "attachment_fit_starts",
            "attachment_fit_prediction", "attachment_rigid_patch", "coupling_vs_thesis", "figure17", "checks",
            *(f"freefree_{m}" for m in MODELS), *(f"freefree_tracked_{m}" for m in MODELS),
            "freefree_truth_shell", "freefree_truth_solid"]
    for name in csvs:
        assert (rep / f"{name}.csv").stat().st_size > 0, name
    assert (rep / "calculix_crosscheck.csv").is_file() == ccx_available()
    pngs = ["mode_shapes_transmitter", "coupling_bars", *(f"freefree_{m}" for m in MODELS)]
    for name in pngs:
        assert (rep / f"{name}.png").read_bytes()[:8] == PNG_MAGIC, name
    text = (rep / "report.md").read_text()
    for name in pngs:
        assert f"({name}.png)" in text, f"report.md does not embed {name}.png"


def test_web_page_has_every_section_and_table(coarse):
    """report/index.html beside report.md (in a browser: tests/brm/report/test_web.py)."""
    md = (coarse / "report" / "report.md").read_text()
    page = (coarse / "report" / "index.html").read_text()
    headings = re.findall(r"^##+ (.+)$", md, flags=re.M)
    at = [page.index(f">{html.escape(h, quote=False)}</h") for h in headings]
    assert at == sorted(at)  # every section, in report.md's order
    assert page.count('class="sortable"') == len(re.findall(r"^\|(?:---\|)+$", md, flags=re.M))
    figures = re.findall(r'class="brm-figure[^"]*" data-source="([^"]+)"', page)
    assert [f for f in figures if f != "page"] == re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)  # + page-only ones
    assert page.count('id="cantilever-viewer"') == 1 and page.count('id="assembled-viewer"') == 1
    assert len(page.encode()) <= 20e6


# ---------------------------------------------------------------------- modal sets, physics


def _torsion_closed_form_hz(body) -> float:
    """First torsion mode of a clamped–free shaft: f = (1/4L)·√(G/ρ)."""
    return math.sqrt(body.shear_modulus / body.density) / (4.0 * body.length)


def test_torsion_closed_form_value():
    assert _torsion_closed_form_hz(preset("transmitter")) == pytest.approx(25.3806, rel=2e-6)


@pytest.mark.parametrize("model", MODELS)
def test_transmitter_modes_physical(coarse, model):
    s = read_modal_set(coarse / "modal" / f"transmitter.{model}.json")
    assert s.name == f"transmitter.{model}" and s.model == model and s.n_modes == 20
    f = s.frequencies_hz
    assert np.all(np.diff(f) >= 0)
    # Axisymmetric tube on an axisymmetric clamp: a degenerate first bending pair.
    assert {s.mode_types[0], s.mode_types[1]} == {"bending_t1", "bending_t2"}
    assert f[1] == pytest.approx(f[0], rel=1e-9)
    assert 12.1 < f[0] < 12.4
    assert s.mode_types[2] == "torsion"
    # The 10-element beam's torsion is 0.10 % stiff (consistent mass, O(h²)); shell/solid < 0.1 %.
    rtol = 1.5e-3 if model == "beam" else 1e-3
    assert f[2] == pytest.approx(_torsion_closed_form_hz(preset("transmitter")), rel=rtol)
    assert all(c["passed"] for c in s.checks.values())
    # M_AR about A holds the body's mass (Figure 11 geometry, ρ = 233.23 kg/m³).
    assert s.M_AR[0, 0] == pytest.approx(preset("transmitter").mass, rel=1e-3)


@pytest.mark.parametrize("model", MODELS)
def test_receiver_over_transmitter_is_sqrt_density_ratio(coarse, model):
    """Same geometry and E, M ∝ ρ: every frequency scales by √(ρ_t/ρ_r) = 1.52711."""
    ft = read_modal_set(coarse / "modal" / f"transmitter.{model}.json").frequencies_hz
    fr = read_modal_set(coarse / "modal" / f"receiver.{model}.json").frequencies_hz
    np.testing.assert_allclose(fr / ft, math.sqrt(DENSITY_RATIO), rtol=1e-6)


def test_modal_exports_agree_with_json(coarse):
    s = read_modal_set(coarse / "modal" / "transmitter.solid.json")
    table = pd.read_csv(coarse / "modal" / "transmitter.solid.csv")
    np.testing.assert_allclose(table["frequency_hz"], s.frequencies_hz, rtol=1e-12)
    assert tuple(table["type"]) == s.mode_types
    vtu = meshio.read(coarse / "modal" / "transmitter.solid.vtu")
    np.testing.assert_allclose(vtu.points, s.shapes.points)
    assert len([k for k in vtu.point_data if k.startswith("mode")]) >= s.n_modes


# ------------------------------------------------------------------------------ report CSVs


def test_modes_vs_nastran(coarse):
    df = _csv(coarse, "modes_vs_nastran")
    assert {"body", "model", "mode", "ours_hz", "type", "figure12_nastran_hz", "diff_vs_figure12_pct",
            "ours_x0.1_hz", "figure13_hz", "diff_x0.1_vs_figure13_pct"} <= set(df.columns)
    assert len(df) == len(BODIES) * len(MODELS) * 10
    s = read_modal_set(coarse / "modal" / "receiver.shell.json")
    rows = df[(df["body"] == "receiver") & (df["model"] == "shell")].sort_values("mode")
    np.testing.assert_allclose(rows["ours_hz"], s.frequencies_hz[:len(rows)], rtol=1e-9)
    np.testing.assert_allclose(df["diff_vs_figure12_pct"], 100 * (df["ours_hz"] / df["figure12_nastran_hz"] - 1),
                               rtol=1e-8, atol=1e-9)
    np.testing.assert_allclose(df["ours_x0.1_hz"], 0.1 * df["ours_hz"], rtol=1e-9)


def test_attachment_fit_numbers_come_from_the_mesh_they_name(coarse):
    """Section 1's fit: the fitted patch re-solved here on a freshly built mesh of each named level
    gives the report's frequencies; one level finer changes them by no more than the mesh error the
    report prints; the clamped rectangle selects the same region on both meshes; the base row is
    the modal set's own solve."""
    from brm.studies import attachment_fit as af
    modes, sens = _csv(coarse, "attachment_fit_modes"), _csv(coarse, "attachment_fit_sensitivity")
    assert list(sens["parameter"]) == list(af.PARAMS) and set(sens["mesh"]) == {"coarse"}
    assert set(modes["mesh"]) == {"coarse", "default"}
    x = sens["value"].to_numpy(dtype=float)
    target = np.asarray(modes.loc[modes["mesh"] == "coarse", "figure12_hz"], dtype=float)
    for level in ("coarse", "default"):
        ev = af.Evaluator(af.build_model(preset("transmitter"), "solid", level), target, level)
        ours = modes.loc[modes["mesh"] == level, "our_hz"].to_numpy(dtype=float)
        np.testing.assert_allclose(ev.modes(x)[0], ours, rtol=1e-6)
    f = {m: modes.loc[modes["mesh"] == m, "our_hz"].to_numpy(dtype=float) for m in ("coarse", "default")}
    text = (coarse / "report" / "report.md").read_text()
    printed = float(text.split("`coarse` → `default`) is ")[1].split(" %")[0])
    assert 100 * np.max(np.abs(f["default"] / f["coarse"] - 1)) <= printed + 5e-4
    assert "**Fitted (mesh `coarse`):**" in text
    # the reduced objective's error at the optimum, against a full solve there, within its bound
    stated = text.split("**The reduced model's error at the optimum** on `coarse`")[1]
    error = float(stated.split("): ")[1].split(",")[0])
    assert 0.0 <= error <= af.RESIDUAL_TOL
    rigid = _csv(coarse, "attachment_rigid_patch")
    ext = rigid.drop_duplicates("mesh").set_index("mesh")
    for col in ("z_min_m", "z_max_m", "angle_min_deg", "angle_max_deg"):
        assert ext.loc["coarse", col] == pytest.approx(ext.loc["default", col], abs=1e-9)
    assert ext.loc["default", "n_nodes"] > ext.loc["coarse", "n_nodes"]
    solid = read_modal_set(coarse / "modal" / "transmitter.solid.json")
    base = re_first = solid.frequencies_hz[:af.N_TARGET]
    assert f"The base clamp on `coarse`: {' / '.join(f'{v:.2f}' for v in base)} Hz" in text, re_first


def test_figure17_roots(coarse):
    df = _csv(coarse, "figure17")
    assert len(df) == 10
    imag = df[df["imaginary"]]
    real = df[~df["imaginary"]]
    assert len(imag) == 3 and all(str(v).endswith("i") for v in imag["ours_with_coupling_rad_s"])
    np.testing.assert_allclose(real["ours_with_coupling_rad_s"].astype(float), FIGURE17_REAL_RAD_S, atol=2e-3)
    # Without coupling the ten single-body ω come back exactly.
    np.testing.assert_allclose(df["ours_without_coupling_rad_s"], df["thesis_without_coupling_rad_s"], atol=1e-9)


def test_checks_all_pass(coarse):
    df = _csv(coarse, "checks")
    assert list(df.columns) == ["scope", "check", "value", "limit", "status"]
    n_calculix = 2 if ccx_available() else 0  # frequencies and participation factors vs ccx
    # the truth study: per model its estimate check, and 5 checks at each of 4 angles for shell and solid
    # (each solved by certified Rayleigh–Ritz: the roots' bound is one of them)
    n_truth = len(MODELS) + 2 * 4 * 5
    assert len(df) == len(BODIES) * len(MODELS) * 4 + len(MODELS) * 2 + n_calculix + n_truth
    assert (df["scope"] == "calculix.transmitter.solid").sum() == n_calculix
    assert set(df["status"]) == {"PASS"}
    assert np.all(df["value"] < df["limit"])


@pytest.mark.parametrize("model", MODELS)
def test_freefree_table(coarse, model):
    df = _csv(coarse, f"freefree_{model}")
    assert len(df) == 181
    np.testing.assert_allclose(df["alpha_deg"], np.linspace(0.0, 180.0, 181), atol=1e-9)
    f = _freefree_hz(coarse, model)
    assert f.shape[1] == 2 * 20  # both bodies' elastic modes
    assert np.all(np.isfinite(f)) and np.all(f > 0)
    assert np.all(np.diff(f, axis=1) >= -1e-9)
    assert df["rigid_ok"].all() and df["m_positive_definite"].all() and (df["n_unstable"] == 0).all()


def test_freefree_listed_roots_are_within_their_stated_error(coarse):
    """Read back from the files: every root the report lists as converged lies within its stated
    error of the full FE model at every sampled angle, the default band holds the first 12 roots,
    and no CMS root lies below the full model's root of the same order (Rayleigh–Ritz)."""
    tracked, truth = _csv(coarse, "freefree_tracked_solid"), _csv(coarse, "freefree_truth_solid")
    assert set(truth["alpha_deg"]) == {0.0, 45.0, 90.0, 180.0}
    for a, g in truth.groupby("alpha_deg"):
        err = 100 * (g.sort_values("cms_root")["cms_hz"].to_numpy() / g.sort_values("full_root")["full_hz"].to_numpy() - 1)
        t = tracked[np.isclose(tracked["alpha_deg"], a)].sort_values("root")
        ok, stated = t["converged"].to_numpy(), t["stated_error_pct"].to_numpy()
        assert len(t) == len(err) and ok[:12].all()
        assert np.all(err[ok] <= stated[ok]) and np.all(stated[ok] <= 0.5) and err.min() > -1e-7
    always = tracked.groupby("root")["converged"].all()
    section = next(p for p in (coarse / "report" / "report.md").read_text().split("\n## ") if "converged band" in p)
    section = section.split("**solid**")[1].split("Full FE model")[0]  # the solid's paragraph and table
    listed = [int(line.split("|")[1]) for line in section.splitlines() if re.match(r"\| \d+ \| ", line)]
    assert listed == list(always[always].index)
    trusted = float(re.search(r"trusted up to ([0-9.]+) Hz", section).group(1))
    first_bad = int(always.index[~always.to_numpy()][0])
    assert trusted == pytest.approx(tracked[tracked["root"] == first_bad]["frequency_hz"].min(), abs=0.006)


def test_coupling_vs_thesis(coarse):
    df = _csv(coarse, "coupling_vs_thesis")
    assert {"model", "body", "mode", "fe_rx", "fe_ry", "fe_rz", "figure14_rx", "row_norm_ratio_fe_over_thesis",
            "fe_bound_ratio", "thesis_bound_ratio"} <= set(df.columns)
    assert set(df["model"]) == set(MODELS)
    assert set(df["body"]) == {*BODIES, "spacecraft"}
    assert np.all(df["thesis_bound_ratio"] > 1e3)  # Figure 14 violates Σ M_AEOᵀ M_AEO ≤ M_ARO
    assert np.all((df["fe_bound_ratio"] > 0) & (df["fe_bound_ratio"] <= 1.0))  # every FE set satisfies it
    modes = df[df["body"] != "spacecraft"]
    assert set(modes["mode"]) == {1, 2, 3, 4, 5}


def test_side_attachment_clamps_the_rectangle_it_names(tmp_path):
    """--attachment side (1 m × 90° at mid-length): the coarse shell's nodes 1/2 m apart would
    not resolve ±45°; the mesh is built on the patch's edges, so the clamped nodes span exactly
    z 1.5–2.5 m and −45°..45° (read back from the modal set and its VTU)."""
    from fem.attachment import region_extent
    from fem.mesh import Mesh
    assert _run(tmp_path, "--attachment", "side", "--models", "shell", "--mesh", "coarse", "--alpha-points", "3",
                "--quiet", "--skip", "convergence,control,truth") == 0
    s = read_modal_set(tmp_path / "modal" / "transmitter.shell.json")
    points = meshio.read(tmp_path / "modal" / "transmitter.shell.vtu").points
    ext = region_extent(Mesh(points, np.zeros((0, 9), int), "quad9"), np.array(s.attachment["region_nodes"]))
    assert (ext["z_min_m"], ext["z_max_m"]) == pytest.approx((1.5, 2.5), abs=1e-9)
    assert (ext["angle_min_deg"], ext["angle_max_deg"]) == pytest.approx((-45.0, 45.0), abs=1e-6)
    text = (tmp_path / "report" / "report.md").read_text()
    assert "Not run: the fit uses the hex20 solid" in text
    n = len(s.attachment["region_nodes"])
    assert f"shell {n} nodes, z 1.500–2.500 m, angle -45.00° to 45.00°" in text  # the report names what it clamped


def test_report_states_disagreements_with_numbers(coarse):
    text = (coarse / "report" / "report.md").read_text()
    assert "We disagree with Figure 12" in text and "We disagree with Figure 14" in text
    for model in MODELS:  # each model's computed first bending frequency, as printed in section 1
        f1 = read_modal_set(coarse / "modal" / f"transmitter.{model}.json").frequencies_hz[0]
        assert f"{f1:.2f} Hz" in text, model
    assert f"{_torsion_closed_form_hz(preset('transmitter')):.2f} Hz" in text
    sc = _csv(coarse, "coupling_vs_thesis").query("body == 'spacecraft'").iloc[0]
    assert f"spacecraft ratio {sc['fe_bound_ratio']:.3f}" in text
    assert f"{sc['thesis_bound_ratio']:.3g}" in text
    assert "three imaginary roots" in text
    assert f"{len(_csv(coarse, 'checks'))} checks, 0 failed" in text
    assert "frequency scale S = 1." in text and "**Frequency scale.**" not in text


# ------------------------------------------------------------------------------ exit codes


def _one_line_error(capsys, *names):
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pipeline.py: error: "), err
    for name in names:
        assert name in lines[0], f"{name!r} not in {lines[0]!r}"
    return lines[0]


@pytest.mark.parametrize("args, names", [
    (["--mesh", "bogus"], ["--mesh", "bogus"]),
    (["--models", "beam,foo"], ["--models", "foo"]),
    (["--n-modes", "3"], ["--n-modes", "3"]),
    (["--n-modes", "99"], ["--n-modes", "99"]),
    (["--alpha-points", "1"], ["--alpha-points"]),
    (["--frequency-scale", "-1"], ["--frequency-scale", "-1"]),
    (["--frequency-scale", "nan"], ["--frequency-scale"]),
    (["--attachment", "top"], ["--attachment", "top"]),
])
def test_bad_option_exits_2(tmp_path, capsys, args, names):
    assert _run(tmp_path, "--quiet", *args) == 2
    _one_line_error(capsys, *names)


@pytest.mark.parametrize("text, args, names", [
    ("colour = 1\n", [], ["cfg.toml", "colour"]),
    ("models = [\n", [], ["cfg.toml", "not valid TOML"]),
    # A full count table so the mesh module itself rejects n_theta (FEInputError from fem).
    ("[meshes.solid]\nn_theta = -4\nn_r = 1\nn_z = 6\n", ["--models", "solid", "--mesh", "coarse"],
     ["n_theta", "-4"]),
    ('[attachment]\nkind = "side"\nz_length = -1\n', ["--models", "beam", "--mesh", "coarse"],
     ["z_length", "-1"]),
    ("[bodies.transmitter]\ndensity = -1.0\n", ["--models", "beam", "--mesh", "coarse"], ["density"]),
])
def test_bad_config_exits_2(tmp_path, capsys, text, args, names):
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(text)
    assert _run(tmp_path / "out", "--quiet", "--config", str(cfg), *args) == 2
    _one_line_error(capsys, *names)


def test_missing_config_exits_2(tmp_path, capsys):
    assert _run(tmp_path, "--quiet", "--config", str(tmp_path / "absent.toml")) == 2
    _one_line_error(capsys, "--config", "absent.toml")


def test_partial_mesh_counts_bad_n_theta_exits_2(tmp_path, capsys):
    cfg = tmp_path / "cfg.toml"
    cfg.write_text("[meshes.solid]\nn_theta = -4\n")
    assert _run(tmp_path / "out", "--quiet", "--config", str(cfg), "--models", "solid", "--mesh", "coarse") == 2
    _one_line_error(capsys, "n_theta", "-4")


def test_subprocess_bad_mesh_exit_code():
    r = subprocess.run([sys.executable, "pipeline.py", "--mesh", "bogus", "--out", "/nonexistent/never"],
                       cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert r.stdout == "" and "Traceback" not in r.stderr
    assert r.stderr.strip().splitlines() == [
        "pipeline.py: error: --mesh = 'bogus' is not allowed; allowed: one of ['coarse', 'default', 'fine']"]


def test_help_lists_every_option():
    r = subprocess.run([sys.executable, "pipeline.py", "--help"], cwd=REPO, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0 and r.stderr == ""
    for opt in OPTIONS:
        assert opt in r.stdout, opt
        assert opt in run_command.__doc__, opt  # the command docstring's usage line too


def test_failed_self_check_exits_1_and_still_reports(tmp_path, monkeypatch, capsys):
    # The beam's M_AR is exact to ~2e-14; a zero tolerance must fail that check for both bodies.
    monkeypatch.setitem(fem.model.FAMILIES, "beam", dataclasses.replace(fem.model.FAMILIES["beam"], rigid_mass_rtol=0.0))
    assert _run(tmp_path, "--models", "beam", "--mesh", "coarse", "--alpha-points", "3", "--quiet",
                "--skip", "convergence,control,truth") == 1
    err = capsys.readouterr().err
    assert "self-check failed" in err and "transmitter.beam:M_AR_vs_geometry_rel" in err
    checks = pd.read_csv(tmp_path / "report" / "checks.csv")
    failed = checks[checks["status"] == "FAIL"]
    assert sorted(failed["scope"] + ":" + failed["check"]) == [
        "receiver.beam:M_AR_vs_geometry_rel", "transmitter.beam:M_AR_vs_geometry_rel"]
    assert (checks["status"] == "PASS").sum() == len(checks) - 2
    text = (tmp_path / "report" / "report.md").read_text()
    assert f"{len(checks)} checks, 2 failed" in text and "FAIL" in text
    # The failing check is recorded in the modal set as well.
    s = read_modal_set(tmp_path / "modal" / "transmitter.beam.json")
    assert s.checks["M_AR_vs_geometry_rel"]["passed"] is False


# ------------------------------------------------------------------- determinism, scale S


def _files(out: Path, sub: str, exts) -> dict:
    return {p.name: p.read_bytes() for p in sorted((out / sub).iterdir()) if p.suffix.lstrip(".") in exts}


def test_two_runs_are_byte_identical(small_runs):
    a, b = small_runs["a"], small_runs["b"]
    modal_a = _files(a, "modal", {"json", "npz", "csv", "vtu"})
    assert len(modal_a) == 2 * 2 * 4 + 3  # 2 bodies × 2 models × 4 files + thesis collection and members
    assert modal_a == _files(b, "modal", {"json", "npz", "csv", "vtu"})
    report_a = _files(a, "report", {"csv"})
    assert "freefree_beam.csv" in report_a and "checks.csv" in report_a
    for name, data in report_a.items():
        assert data == (b / "report" / name).read_bytes(), name
    # the web page too, but for its wall-time section (as report.md's)
    page = [without_wall_time("index.html", (r / "report" / "index.html").read_bytes()) for r in (a, b)]
    assert page[0] == page[1] and len(page[0]) > 1e6


def test_frequency_scale_leaves_modal_files_and_scales_freefree(small_runs):
    a, s = small_runs["a"], small_runs["s01"]
    assert _files(s, "modal", {"json", "npz", "csv"}) == _files(a, "modal", {"json", "npz", "csv"})
    for name in ("modes_vs_nastran", "coupling_vs_thesis"):  # unscaled FE values
        assert (s / "report" / f"{name}.csv").read_bytes() == (a / "report" / f"{name}.csv").read_bytes()
    for model in ("beam", "shell"):
        # Eq 25: K_EE = diag(ω²) and M unchanged, so every root scales by S exactly
        # (to the 9 significant digits of the CSV).
        np.testing.assert_allclose(_freefree_hz(s, model), 0.1 * _freefree_hz(a, model), rtol=2e-8)
    text = (s / "report" / "report.md").read_text()
    assert "**Frequency scale.**" in text and "S = 0.1" in text


def test_unwritable_out_exits_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert pipeline.main(["--quiet", "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0] and "Traceback" not in err[0]


# ------------------------------------------------------------ the files feed the dynamics


@pytest.mark.parametrize("run, scale", [("a", "1"), ("s01", "0.1")])
@pytest.mark.parametrize("model", ["beam", "shell"])
def test_brm_dyn_freefree_on_pipeline_files_reproduces_its_csv(small_runs, tmp_path, run, scale, model):
    out = small_runs[run]
    rc = brm_dyn_main(["freefree", "--transmitter", str(out / "modal" / f"transmitter.{model}.json"),
                       "--receiver", str(out / "modal" / f"receiver.{model}.json"), "--alpha-points", "11",
                       "--frequency-scale", scale, "--out", str(tmp_path)])
    assert rc == 0
    name = f"freefree_{model}.csv"
    assert (tmp_path / name).read_bytes() == (out / "report" / name).read_bytes()


def test_export_all_writes_every_format_and_reads_back(small_runs):
    pytest.importorskip("pyyeti")  # the OP4 and DMIG readers (extra interop)
    out = small_runs["a"]
    names = sorted(p.name for p in (out / "export").iterdir())
    assert names == sorted(f"{b}.{m}.{x}" for b in BODIES for m in ("beam", "shell")
                           for x in ("op4", "binary.op4", "dmig", "mat", "extse.asm", "extse.pch", "extse.op4", "fem",
                                     "uff", "pvd", "modes"))
    s = read_modal_set(out / "modal" / "transmitter.shell.json")
    for x in ("op4", "binary.op4", "dmig", "mat", "extse.asm"):
        back = read_set(out / "export" / f"transmitter.shell.{x}", body="transmitter", units="SI")
        np.testing.assert_allclose(back.frequencies_hz, s.frequencies_hz, rtol=1e-10)
    assert not (small_runs["b"] / "export").exists()  # default: no export
