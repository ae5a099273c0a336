"""The main job and the modal files against a hostile user: every bad option, config key or
value is refused with exit 2 and one line naming it and the allowed range, before any FE work;
an internal error is exit 70 with a log file; a set edited so that it contradicts itself is
refused by its cross-checks even when its content checksum is recomputed; a density override
moves the default layout's bodies (B* stays at the origin) and is refused before any solve with
a fixed user layout."""

import json

import numpy as np
import pytest

import pipeline
from brm import pipeline as job
from brm_dyn.spacecraft.layout import default_layout_path
from fem.body import preset
from fem.modal_export import as_modal_set
from fem.model import build_model
from fem.modes import cantilever_modes
from modal_data import ModalDataError, read_modal_set, write_modal_set
from brm_kernel.rigid_body import skew
from modal_data.validate import content_digest, validate

SMALL = ["--models", "beam", "--mesh", "coarse", "--n-modes", "5", "--alpha-points", "3", "--quiet",
         "--skip", "convergence,control,truth"]


@pytest.fixture
def no_fe_work(monkeypatch):
    """Fail the test if the FE stage starts."""
    def refuse(*a, **k):
        raise AssertionError("the FE stage started before the input was checked")
    monkeypatch.setattr(job, "build_mesh", refuse)


def _one_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


# (id, command-line options, fragments the one error line must hold)
BAD_OPTIONS = [
    ("alpha_points_huge", ["--alpha-points", "100000000"], ["--alpha-points", "100000000", "2..3601"]),
    ("alpha_points_one", ["--alpha-points", "1"], ["--alpha-points", "2..3601"]),
    ("alpha_points_negative", ["--alpha-points", "-5"], ["--alpha-points", "-5"]),
    ("n_modes_huge", ["--n-modes", "1000000000"], ["--n-modes", "5 <= N <= 50"]),
    ("n_modes_zero", ["--n-modes", "0"], ["--n-modes", "0"]),
    ("scale_1e300", ["--frequency-scale", "1e300"], ["--frequency-scale", "1e+300", "0.001..1000"]),
    ("scale_tiny", ["--frequency-scale", "1e-300"], ["--frequency-scale", "0.001..1000"]),
    ("scale_negative", ["--frequency-scale", "-1"], ["--frequency-scale", "-1.0"]),
    ("scale_nan", ["--frequency-scale", "nan"], ["--frequency-scale", "nan"]),
    ("scale_inf", ["--frequency-scale", "inf"], ["--frequency-scale", "inf"]),
    ("models_repeated", ["--models", "beam,beam"], ["--models", "distinct"]),
    ("models_unknown", ["--models", "plate"], ["--models", "plate"]),
    ("models_empty", ["--models", ""], ["--models"]),
    ("mesh_unknown", ["--mesh", "ultra"], ["--mesh", "ultra"]),
    ("attachment_unknown", ["--attachment", "top"], ["--attachment", "top"]),
    ("config_missing", ["--config", "/nonexistent/run.toml"], ["--config", "/nonexistent/run.toml"]),
]


@pytest.mark.parametrize("options, fragments", [c[1:] for c in BAD_OPTIONS], ids=[c[0] for c in BAD_OPTIONS])
def test_bad_option_exits_2_naming_it(tmp_path, capsys, no_fe_work, options, fragments):
    assert pipeline.main(["--out", str(tmp_path / "out"), "--quiet", *options]) == 2
    line = _one_line(capsys)
    assert line.startswith("pipeline.py: error: ") and "allowed" in line
    for f in fragments:
        assert f in line, line


def test_empty_out_is_refused(tmp_path, capsys, no_fe_work, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert pipeline.main(["--out", "", "--quiet"]) == 2
    assert "--out" in _one_line(capsys)
    assert list(tmp_path.iterdir()) == []  # nothing written into the working directory


# (id, TOML text, fragments of the error line)
BAD_CONFIGS = [
    ("models_number", "models = 3", ["models", "3"]),
    ("models_table", "[models]\nbeam = 1", ["models", "{'beam': 1}"]),
    ("models_unknown", 'models = ["plate"]', ["models", "plate"]),
    ("n_modes_text", 'n_modes = "10"', ["n_modes", "'10'", "an integer"]),
    ("n_modes_float", "n_modes = 1e300", ["n_modes", "1e+300"]),
    ("n_modes_huge", "n_modes = 100000", ["n_modes", "5 <= N <= 50"]),
    ("alpha_points_huge", "alpha_points = 10000000", ["alpha_points", "2..3601"]),
    ("alpha_points_bool", "alpha_points = true", ["alpha_points", "True"]),
    ("scale_1e300", "frequency_scale = 1e300", ["frequency_scale", "0.001..1000"]),
    ("scale_text", 'frequency_scale = "0.1"', ["frequency_scale", "'0.1'"]),
    ("mesh_table", "[mesh]\nlevel = 1", ["mesh"]),
    ("top_key_typo", "n_mode = 10", ["n_mode", "keys"]),
    ("layout_number", "layout = 3", ["layout", "a file path"]),
    ("layout_missing", 'layout = "nowhere.toml"', ["layout", "nowhere.toml"]),
    ("density_1e300", "[bodies.transmitter]\ndensity = 1e300", ["bodies.transmitter.density", "1e+300", "1..25000"]),
    ("density_zero", "[bodies.receiver]\ndensity = 0", ["bodies.receiver.density", "0"]),
    ("density_text", '[bodies.receiver]\ndensity = "heavy"', ["bodies.receiver.density", "heavy"]),
    ("youngs_1e300", "[bodies.transmitter]\nyoungs_modulus = 1e300", ["youngs_modulus", "1.5e+12"]),
    ("poisson_half", "[bodies.transmitter]\npoisson_ratio = 0.5", ["poisson_ratio", "0..0.49"]),
    ("length_tiny", "[bodies.transmitter]\nlength = 1e-9", ["bodies.transmitter.length", "1e-09"]),
    ("diameter_huge", "[bodies.transmitter]\nouter_diameter = 1e6", ["outer_diameter", "1000000.0"]),
    ("inner_above_outer", "[bodies.transmitter]\ninner_diameter = 3.0", ["inner_diameter", "outer_diameter"]),
    ("body_key_typo", "[bodies.transmitter]\ndensty = 200.0", ["bodies.transmitter.densty"]),
    ("body_unknown", "[bodies.mirror]\ndensity = 200.0", ["bodies.mirror"]),
    ("bodies_list", "bodies = [1, 2]", ["bodies", "a table"]),
    ("body_list", "[bodies]\ntransmitter = [1, 2]", ["bodies.transmitter"]),
    ("mesh_typo_model_not_run", "models = ['beam']\n[meshes.solid]\nn_thetta = 8", ["meshes.solid.n_thetta", "n_theta"]),
    ("mesh_count_float", "[meshes.beam]\nn_elements = 10.5", ["meshes.beam.n_elements", "10.5"]),
    ("mesh_count_huge", "[meshes.beam]\nn_elements = 100000000", ["meshes.beam.n_elements", "integer count"]),
    ("mesh_dof_limit", "models = ['solid']\n[meshes.solid]\nn_theta = 1000\nn_r = 10\nn_z = 1000",
     ["meshes.solid", "DOF", "GiB"]),
    ("mesh_unknown_model", "[meshes.plate]\nn = 3", ["meshes.plate"]),
    ("attachment_kind", '[attachment]\nkind = "glue"', ["attachment.kind", "glue"]),
    ("attachment_1e300", '[attachment]\nkind = "side"\nz_length = 1e300', ["attachment.z_length", "1e+300"]),
    ("attachment_typo", '[attachment]\nkind = "side"\nwidth = 3', ["attachment.width"]),
    ("attachment_off_body", '[attachment]\nkind = "side"\nz_centre = 900.0', ["attachment.z_centre", "wall"]),
    ("attachment_list", "attachment = [1]", ["attachment"]),
    ("not_toml", "models = [", ["not valid TOML"]),
]


@pytest.mark.parametrize("text, fragments", [c[1:] for c in BAD_CONFIGS], ids=[c[0] for c in BAD_CONFIGS])
def test_bad_config_exits_2_naming_the_key(tmp_path, capsys, no_fe_work, text, fragments):
    cfg = tmp_path / "run.toml"
    cfg.write_text(text + "\n")
    assert pipeline.main(["--out", str(tmp_path / "out"), "--quiet", "--config", str(cfg)]) == 2
    line = _one_line(capsys)
    assert line.startswith("pipeline.py: error: ")
    for f in fragments:
        assert f in line, line


def test_config_that_is_not_utf8(tmp_path, capsys, no_fe_work):
    cfg = tmp_path / "run.toml"
    cfg.write_bytes(b'models = ["beam"]\n# \xff\xfe\n')
    assert pipeline.main(["--out", str(tmp_path / "out"), "--quiet", "--config", str(cfg)]) == 2
    assert "not UTF-8" in _one_line(capsys)


def test_layout_that_is_not_utf8(tmp_path, capsys, no_fe_work):
    (tmp_path / "lay.toml").write_bytes(b"\xff\xfe")
    cfg = tmp_path / "run.toml"
    cfg.write_text('layout = "lay.toml"\n')
    assert pipeline.main(["--out", str(tmp_path / "out"), "--quiet", "--config", str(cfg)]) == 2
    assert "lay.toml" in _one_line(capsys)


def test_internal_error_exits_70_with_a_log(tmp_path, capsys, monkeypatch):
    def bug(*a, **k):
        raise ZeroDivisionError("a bug")
    monkeypatch.setattr(job, "cantilever_modes_shared", bug)  # the eigen-solve stage
    out = tmp_path / "out"
    assert pipeline.main(["--out", str(out), *SMALL]) == 70  # out/ created for the log if missing
    line = _one_line(capsys)
    assert "internal error: ZeroDivisionError: a bug" in line
    logs = list(out.glob("pipeline-error.log"))
    assert len(logs) == 1 and str(logs[0]) in line and "Traceback" in logs[0].read_text()


def test_out_of_memory_exits_74(tmp_path, capsys, monkeypatch):
    def oom(*a, **k):
        raise MemoryError
    monkeypatch.setattr(job, "cantilever_modes_shared", oom)  # the eigen-solve stage
    assert pipeline.main(["--out", str(tmp_path / "out"), *SMALL]) == 74
    assert "out of memory" in _one_line(capsys)


# ------------------------------------------------------------------ density override, layout


def test_density_override_moves_the_default_layout(tmp_path, capsys):
    cfg = tmp_path / "run.toml"
    cfg.write_text("[bodies.transmitter]\ndensity = 400.0\n")
    out = tmp_path / "out"
    assert pipeline.main(["--out", str(out), *SMALL, "--config", str(cfg)]) == 0
    s = read_modal_set(out / "modal" / "transmitter.beam.json")
    assert s.material["density"] == 400.0
    assert s.M_AR[0, 0] == pytest.approx(400.0 / 233.23 * preset("transmitter").mass, rel=1e-12)
    assert "default layout from the bodies' masses" in (out / "report" / "report.md").read_text()


def test_density_override_with_a_fixed_layout_is_refused_before_any_solve(tmp_path, capsys, no_fe_work):
    cfg = tmp_path / "run.toml"
    cfg.write_text(f'layout = "{default_layout_path()}"\n[bodies.transmitter]\ndensity = 400.0\n')
    assert pipeline.main(["--out", str(tmp_path / "out"), "--quiet", "--config", str(cfg)]) == 2
    line = _one_line(capsys)
    assert "bodies.transmitter.density = 400.0" in line and "B*" in line and "leave the layout out" in line


# ------------------------------------------------------- self-contradicting sets (cross-checks)


@pytest.fixture(scope="module")
def beam_set():
    return as_modal_set(cantilever_modes(build_model(preset("transmitter"), "beam", "coarse"), None, 5))


def _move_cm(doc, dx):
    M = np.array(doc["M_AR"])
    m = M[0, 0]
    S = skew(np.array([dx, 0.0, 0.0]))
    M[3:, :3] += m * S
    M[:3, 3:] -= m * S
    doc["M_AR"] = M.tolist()


def _swap_types(doc):
    t = doc["mode_types"]
    t[0], t[2] = t[2], t[0]


CONTRADICTIONS = [
    ("density", lambda d: d["material"].__setitem__("density", 1.5 * d["material"]["density"]), "M_AR",
     "differs from density × annulus volume"),
    ("outer_diameter", lambda d: d["geometry"].__setitem__("outer_diameter", d["geometry"]["outer_diameter"] + 0.2),
     "M_AR", "differs from density × annulus volume"),
    ("inner_diameter", lambda d: d["geometry"].__setitem__("inner_diameter", 0.0), "M_AR", "annulus volume"),
    ("length", lambda d: d["geometry"].__setitem__("length", 5.0), "M_AR", "annulus volume"),
    ("first_moment_x", lambda d: _move_cm(d, 0.05), "M_AR", "first moments put the centre of mass"),
    ("first_moment_tiny", lambda d: _move_cm(d, 1e-4), "M_AR", "first moments put the centre of mass"),
    ("coupling_point", lambda d: d["coupling"].__setitem__("coordinates", [0.0, 0.0, 0.5]), "coupling.coordinates",
     "attachment.point_A"),
    ("body_vs_name", lambda d: d.__setitem__("body", "receiver"), "name", "body and model say 'receiver.beam'"),
    ("model_vs_mesh", lambda d: d.__setitem__("model", "shell"), "model", "but mesh.family is 'beam'"),
    ("model_vs_name", lambda d: (d.__setitem__("model", "shell"), d["mesh"].__setitem__("family", "shell")), "name",
     "body and model say"),
    ("mode_types_swapped", _swap_types, "mode_types", "its M_AE and M_AR make it"),
    ("mode_type_renamed", lambda d: d["mode_types"].__setitem__(2, "axial"), "mode_types", "stored as 'axial'"),
]


@pytest.mark.parametrize("edit, key, reason", [c[1:] for c in CONTRADICTIONS], ids=[c[0] for c in CONTRADICTIONS])
def test_self_contradicting_set_is_refused_even_with_its_checksum_recomputed(tmp_path, beam_set, edit, key, reason):
    path = write_modal_set(tmp_path, beam_set)
    assert validate(path) == []
    doc = json.loads(path.read_text(encoding="utf-8"))
    edit(doc)
    doc["content_sha256"] = content_digest(doc)  # an editor who knows the checksum
    path.write_text(json.dumps(doc, indent=1, sort_keys=True), encoding="utf-8")
    errors = [f for f in validate(path) if f.severity == "error"]
    assert errors and "content_sha256" not in {f.key for f in errors}
    assert (errors[0].key, reason in errors[0].reason) == (key, True), errors
    with pytest.raises(ModalDataError) as info:
        read_modal_set(path)
    assert info.value.key == key


def test_any_edit_without_the_checksum_is_refused(tmp_path, beam_set):
    path = write_modal_set(tmp_path, beam_set)
    doc = json.loads(path.read_text(encoding="utf-8"))
    doc["provenance"]["mesh_level"] = "fine"  # harmless-looking, no cross-check covers it
    path.write_text(json.dumps(doc), encoding="utf-8")
    with pytest.raises(ModalDataError) as info:
        read_modal_set(path)
    assert info.value.key == "content_sha256" and "edited after it was written" in str(info.value)


@pytest.mark.parametrize("options, fragment", [
    (["--n-modes", "ten"], "argument --n-modes: invalid int value: 'ten'"),
    (["--alpha-points", "1.5"], "argument --alpha-points: invalid int value"),
    (["--frequency-scale", "x"], "argument --frequency-scale: invalid float value"),
    (["--bogus"], "unrecognized arguments: --bogus"),
    (["--out"], "argument --out: expected one argument"),
])
def test_unparsable_option_is_one_line_exit_2(capsys, options, fragment):
    with pytest.raises(SystemExit) as info:
        pipeline.main(options)
    assert info.value.code == 2
    line = _one_line(capsys)
    assert line.startswith("pipeline.py: error: ") and fragment in line


# (id, layout TOML, fragment of the error line)
BAD_LAYOUTS = [
    ("origin_1e300", "[transmitter]\norigin_m = [1e300, 0, -2]\n[receiver]\norigin_m = [1, 0, -2]", "±1000 m"),
    ("origin_text", '[transmitter]\norigin_m = "here"\n[receiver]\norigin_m = [1, 0, 0]', "transmitter.origin_m"),
    ("origin_short", "[transmitter]\norigin_m = [0, 0]\n[receiver]\norigin_m = [1, 0, 0]", "transmitter.origin_m"),
    ("extra_key", "[transmitter]\norigin_m = [0, 0, 0]\nmass = 3\n[receiver]\norigin_m = [1, 0, 0]", "transmitter.mass"),
    ("receiver_missing", "[transmitter]\norigin_m = [0, 0, 0]", "[receiver]"),
    ("gimbal_axis", '[gimbal]\naxis = "t2"\n[transmitter]\norigin_m = [0, 0, 0]\n[receiver]\norigin_m = [1, 0, 0]',
     "gimbal.axis"),
]


@pytest.mark.parametrize("text, fragment", [c[1:] for c in BAD_LAYOUTS], ids=[c[0] for c in BAD_LAYOUTS])
def test_bad_layout_is_refused_before_any_solve(tmp_path, capsys, no_fe_work, text, fragment):
    (tmp_path / "lay.toml").write_text(text + "\n")
    cfg = tmp_path / "run.toml"
    cfg.write_text('layout = "lay.toml"\n')
    assert pipeline.main(["--out", str(tmp_path / "out"), "--quiet", "--config", str(cfg)]) == 2
    line = _one_line(capsys)
    assert "lay.toml" in line and fragment in line, line


def test_export_options_of_the_main_job_reach_the_files(tmp_path):
    """run --export dmig,mbdyn --damping-ratio 0.01 --interface-grid 7 --spoint-start 2001 --units mm-t-s:
    the DMIG names GRID 7 / SPOINT 2001… and states mm-t-s, reads back to the SI set; MBDyn gets RG13."""
    pytest.importorskip("pyyeti")
    from modal_data.formats import read_set
    from modal_data.io import read_modal_set
    out = tmp_path / "out"
    assert pipeline.main(["--out", str(out), *SMALL, "--export", "dmig,mbdyn", "--damping-ratio", "0.01",
                          "--interface-grid", "7", "--spoint-start", "2001", "--units", "mm-t-s"]) == 0
    text = (out / "export" / "transmitter.beam.dmig").read_text()
    assert "$ UNITS: mm-t-s" in text and "$ DOF: GRID 7 components 1-6" in text and "SPOINT 2001-2005" in text
    back = read_set(out / "export" / "transmitter.beam.dmig", body="transmitter")
    s = read_modal_set(out / "modal" / "transmitter.beam.json")
    np.testing.assert_allclose(back.omega_rad_s, s.omega_rad_s, rtol=1e-10)
    np.testing.assert_allclose(back.provenance["damping_ratio"], 0.01, rtol=1e-9)
    assert "RECORD GROUP 13" in (out / "export" / "transmitter.beam.fem").read_text()
    assert pipeline.main(["--out", str(tmp_path / "o2"), *SMALL, "--export", "dmig", "--units", "cgs"]) == 2


# ---------------------------------------------------- issue 22: every CLI's ranges, one line each

CLI_RANGES = [  # (CLI argv before --out, the option named)
    (["brm_dyn", "simulate", "--gain", "1e300"], "--gain"),
    (["brm_dyn", "simulate", "--gain", "5e6", "--tau", "1e300"], "--tau"),
    (["brm_dyn", "simulate", "--gain", "5e6", "--frequency-scale", "1e300"], "--frequency-scale"),
    (["brm_dyn", "simulate", "--gain", "5e6", "--frequency-scale", "1e-5"], "--frequency-scale"),
    (["brm_dyn", "simulate", "--gain", "5e6", "--duration", "1e300"], "--duration"),
    (["brm_dyn", "simulate", "--gain", "5e6", "--n-output", "1000000000"], "--n-output"),
    (["brm_dyn", "sweep", "--table", "18", "--frequency-scales", "1e300"], "--frequency-scales"),
    (["brm_dyn", "sweep", "--table", "18", "--duration", "1e300"], "--duration"),
    (["brm_dyn", "sweep", "--table", "18", "--workers", "100000"], "--workers"),
    (["brm_dyn", "freefree", "--transmitter", "{thesis}", "--receiver", "{thesis}", "--frequency-scale", "1e300"],
     "--frequency-scale"),
    (["brm_dyn", "freefree", "--transmitter", "{thesis}", "--receiver", "{thesis}", "--alpha-points", "1000000000000"],
     "n_alpha"),
    (["pipeline", "--frequency-scale", "1e300"], "--frequency-scale"),
]


@pytest.fixture
def thesis_json(tmp_path):
    from modal_data import write_collection
    from modal_data.thesis_sets import THESIS_DESCRIPTION, thesis_modal_sets
    return write_collection(tmp_path / "thesis.json", THESIS_DESCRIPTION, thesis_modal_sets())


def _cli_main(name):
    import importlib
    return importlib.import_module({"brm_dyn": "brm.__main__", "pipeline": "pipeline"}[name]).main


@pytest.mark.parametrize("argv, option", CLI_RANGES, ids=[" ".join(a[1:3]) + " " + o for a, o in CLI_RANGES])
def test_every_cli_applies_the_pipelines_ranges(tmp_path, capsys, thesis_json, argv, option):
    """--frequency-scale 1e300 in freefree/simulate/sweep and simulate --gain 1e300 were an
    OverflowError or ZeroDivisionError (exit 70); the ranges have one home each."""
    args = [a.replace("{thesis}", str(thesis_json)) for a in argv[1:]]
    assert _cli_main(argv[0])([*args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option in err[0] and "Traceback" not in err[0], err


@pytest.mark.parametrize("argv", [["brm_dyn", "simulate", "--gain", "5e6", "--duration", "0.1"],
                                  ["brm_dyn", "sweep", "--table", "18"],
                                  ["brm_dyn", "freefree", "--transmitter", "{thesis}", "--receiver", "{thesis}"]],
                         ids=["simulate", "sweep", "freefree"])
def test_a_too_long_out_is_one_line_in_every_cli(tmp_path, capsys, thesis_json, argv):
    """An --out component over 255 bytes (ENAMETOOLONG) was exit 1 with a traceback."""
    args = [a.replace("{thesis}", str(thesis_json)) for a in argv[1:]]
    assert _cli_main(argv[0])([*args, "--out", str(tmp_path / ("x" * 300))]) == 74
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "File name too long (ENAMETOOLONG)" in err[0], err


def _public_api_cases():
    import numpy as np

    from brm_dyn.freefree.eigen import default_alpha_grid
    from brm_dyn.spacecraft.layout import side_by_side_layout
    from fem.attachment import region_from_config
    from fem.body import preset
    from fem.model import build_model
    from fem.modes import cantilever_modes
    from tests.fixtures.modal_sets import build_fe_set
    return {
        "cantilever_modes(point='abc')": (lambda: cantilever_modes(build_model(preset("transmitter"), "beam", "coarse"),
                                                                   point="abc"), "point"),
        "region_from_config('side')": (lambda: region_from_config("side"), "attachment.z_centre"),
        "region_from_config('base', z_centre=1)": (lambda: region_from_config("base", z_centre=1), "attachment.z_centre"),
        "default_alpha_grid(10**12)": (lambda: default_alpha_grid(10**12), "n_alpha"),
        "with_frequency_scale(1e300)": (lambda: build_fe_set().with_frequency_scale(1e300), "frequency scale"),
        "side_by_side_layout(zero masses)": (lambda: side_by_side_layout({"transmitter": 0.0, "receiver": 0.0},
                                                                         {b: np.zeros(3) for b in ("transmitter",
                                                                                                   "receiver")}),
                                             "masses['transmitter']"),
    }


@pytest.mark.parametrize("case", list(_public_api_cases()))
def test_public_api_bad_arguments_raise_the_documented_input_error(case):
    """These raised TypeError/ValueError/ZeroDivisionError/MemoryError from deep inside."""
    from brm_kernel.errors import InputError
    call, name = _public_api_cases()[case]
    with pytest.raises(InputError) as info:
        call()
    assert str(info.value).startswith(f"{name} = ")


@pytest.mark.parametrize("depth", [50_000, 100_000])
@pytest.mark.parametrize("kind", ["config", "layout"])
def test_deeply_nested_toml_is_bad_input(tmp_path, capsys, kind, depth):
    """A config or layout nested 50 000-100 000 deep was a RecursionError (exit 70)."""
    toml = tmp_path / "deep.toml"
    toml.write_text("a = " + "[" * depth + "]" * depth + "\n")
    if kind == "config":
        import pipeline
        code = pipeline.main(["--config", str(toml), "--out", str(tmp_path / "o"), "--models", "beam"])
    else:
        from brm.__main__ import main
        code = main(["simulate", "--gain", "5e6", "--layout", str(toml), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "nested deeper" in err[0], err


def test_a_superlu_allocation_failure_is_exit_74_naming_the_memory(tmp_path, capsys, monkeypatch):
    """Near the DOF cap under a 6 GB address-space limit SuperLU's SUPERLU_MALLOC RuntimeError was
    exit 70 after 114 s; it is an environment failure naming the memory the factor needs."""
    import scipy.sparse.linalg

    from fem import solver

    def no_memory(*a, **k):
        raise RuntimeError("SUPERLU_MALLOC fails for buf in intCalloc() at line 41 in file ../memory.c")
    monkeypatch.setattr(scipy.sparse.linalg, "splu", no_memory)
    monkeypatch.setattr(solver, "available_methods", lambda: ["superlu-mmd"])
    monkeypatch.setattr(solver, "_resolve", lambda method: "superlu-mmd")
    assert pipeline.main(["--out", str(tmp_path / "out"), *SMALL]) == 74
    line = _one_line(capsys)
    assert "out of memory: the superlu-mmd factorization of the" in line and "GiB" in line


def test_the_mesh_cap_follows_the_machines_memory(tmp_path, capsys, monkeypatch):
    """A mesh the machine cannot hold is refused before any work, naming the memory it needs."""
    import brm.report.config
    monkeypatch.setattr(brm.report.config, "usable_memory_bytes", lambda: 1000)  # bytes; the beam needs ~0.2 MB
    assert pipeline.main(["--out", str(tmp_path / "out"), *SMALL]) == 2
    line = _one_line(capsys)
    assert "a model within this machine's memory (9.31e-07 GiB" in line and "need roughly" in line
