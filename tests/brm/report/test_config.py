"""Run configuration (brm/report/config.py): defaults, TOML, command line; precedence
CLI > TOML > defaults; every bad value raises ConfigError naming the option or key."""

import shutil
from pathlib import Path

import pytest

from brm_dyn.spacecraft.layout import default_layout_path
from brm.report.config import DEFAULT_SIDE_PATCH, ConfigError, RunConfig, load_config
from brm.cli.run import parse_args

FULL_TOML = """
models = ["solid", "beam"]
mesh = "coarse"
n_modes = 12
alpha_points = 5
frequency_scale = 0.1
layout = "lay.toml"
[attachment]
kind = "side"
z_length = 0.5
[bodies.transmitter]
density = 200.0
[meshes.beam]
n_elements = 4
"""


def _config(tmp_path, text: str, *cli) -> RunConfig:
    path = tmp_path / "cfg.toml"
    path.write_text(text)
    return load_config(parse_args(["--config", str(path), *cli]))


@pytest.fixture
def layout_dir(tmp_path):
    shutil.copy(default_layout_path(), tmp_path / "lay.toml")
    return tmp_path


def test_defaults():
    cfg = load_config(parse_args([]))
    assert cfg == RunConfig()
    assert cfg.out == Path("out") and cfg.models == ("beam", "shell", "solid") and cfg.mesh == "default"
    assert cfg.n_modes == 20 and cfg.alpha_points == 181 and cfg.frequency_scale == 1.0
    assert cfg.truth_models == ("shell", "solid") and cfg.truth_angles_deg == (0.0, 45.0, 90.0, 180.0)
    assert cfg.attachment == {"kind": "base"} and cfg.layout is None and cfg.bodies == {} and cfg.meshes == {}
    assert cfg.quiet is False


def test_toml_overrides_defaults(layout_dir):
    cfg = _config(layout_dir, FULL_TOML, "--out", "elsewhere")
    assert cfg.models == ("beam", "solid")  # canonical order, whatever the file's order
    assert (cfg.mesh, cfg.n_modes, cfg.alpha_points, cfg.frequency_scale) == ("coarse", 12, 5, 0.1)
    assert cfg.layout == (layout_dir / "lay.toml").resolve()  # relative to the config file
    assert cfg.attachment == {**DEFAULT_SIDE_PATCH, "kind": "side", "z_length": 0.5}
    assert cfg.bodies == {"transmitter": {"density": 200.0}}
    assert cfg.meshes == {"beam": {"n_elements": 4}}
    assert cfg.out == Path("elsewhere")


def test_cli_overrides_toml(layout_dir):
    cfg = _config(layout_dir, FULL_TOML, "--models", "shell", "--mesh", "fine", "--n-modes", "7",
                  "--alpha-points", "3", "--frequency-scale", "2", "--attachment", "base", "--quiet")
    assert cfg.models == ("shell",)
    assert (cfg.mesh, cfg.n_modes, cfg.alpha_points, cfg.frequency_scale) == ("fine", 7, 3, 2.0)
    assert cfg.attachment == {"kind": "base"} and cfg.quiet is True
    # Keys with no command-line option keep the file's values.
    assert cfg.bodies == {"transmitter": {"density": 200.0}} and cfg.layout == (layout_dir / "lay.toml").resolve()


def test_cli_side_attachment_is_the_default_patch():
    assert load_config(parse_args(["--attachment", "side"])).attachment == {"kind": "side", **DEFAULT_SIDE_PATCH}


def test_models_from_cli_are_canonical_and_stripped():
    assert load_config(parse_args(["--models", " solid , beam"])).models == ("beam", "solid")


def _message(excinfo) -> str:
    msg = str(excinfo.value)
    assert "\n" not in msg
    return msg


@pytest.mark.parametrize("cli, names", [
    (["--mesh", "ultra"], ["--mesh", "'ultra'", "coarse"]),
    (["--models", "beam,beam"], ["--models", "distinct"]),
    (["--models", "beam,plate"], ["--models", "plate"]),
    (["--models", ""], ["--models"]),
    (["--n-modes", "4"], ["--n-modes", "4", "5 <= N <= 50"]),
    (["--n-modes", "51"], ["--n-modes", "51"]),
    (["--alpha-points", "1"], ["--alpha-points", "2..3601"]),
    (["--frequency-scale", "0"], ["--frequency-scale", "0.001..1000"]),
    (["--frequency-scale", "inf"], ["--frequency-scale", "inf"]),
    (["--frequency-scale", "nan"], ["--frequency-scale", "nan"]),
    (["--attachment", "top"], ["--attachment", "'top'"]),
])
def test_bad_cli_value_names_the_option(cli, names):
    with pytest.raises(ConfigError) as e:
        load_config(parse_args(cli))
    msg = _message(e)
    assert "allowed" in msg
    for n in names:
        assert n in msg


@pytest.mark.parametrize("text, names", [
    ("colour = 1\n", ["cfg.toml", "colour"]),
    ('models = ["beam", "beam"]\n', ["cfg.toml", "models"]),
    ("models = []\n", ["cfg.toml", "models"]),
    ('mesh = "ultra"\n', ["cfg.toml", "mesh", "ultra"]),
    ("n_modes = 7.5\n", ["cfg.toml", "n_modes", "7.5", "integer"]),
    ("n_modes = true\n", ["cfg.toml", "n_modes", "True"]),
    ('alpha_points = "x"\n', ["cfg.toml", "alpha_points"]),
    ('frequency_scale = "big"\n', ["cfg.toml", "frequency_scale", "big"]),
    ("layout = 3\n", ["cfg.toml", "layout"]),
    ('layout = "absent.toml"\n', ["cfg.toml", "layout", "absent.toml"]),
    ('attachment = "top"\n', ["cfg.toml", "attachment", "top"]),
    ('[attachment]\nkind = "top"\n', ["cfg.toml", "attachment.kind", "top"]),
    ('[attachment]\nkind = "side"\ncolour = 1\n', ["cfg.toml", "attachment.colour"]),
    ('[attachment]\nkind = "side"\nz_length = "long"\n', ["cfg.toml", "attachment.z_length", "long"]),
    ('[attachment]\nz_centre = 1.0\n', ["cfg.toml", "attachment", "kind = 'base'"]),
    ("bodies = 3\n", ["cfg.toml", "bodies"]),
    ("[bodies.mirror]\ndensity = 1.0\n", ["cfg.toml", "bodies.mirror"]),
    ("[bodies.transmitter]\ncolour = 1.0\n", ["cfg.toml", "bodies.transmitter.colour"]),
    ('[bodies.transmitter]\ndensity = "heavy"\n', ["cfg.toml", "bodies.transmitter.density", "heavy"]),
    ("[meshes.plate]\nn = 1\n", ["cfg.toml", "meshes.plate"]),
    ("[meshes.beam]\nn_elements = 2.5\n", ["cfg.toml", "meshes.beam.n_elements", "2.5", "integer"]),
    ("models = [\n", ["cfg.toml", "not valid TOML"]),
])
def test_bad_toml_value_names_the_key(tmp_path, text, names):
    with pytest.raises(ConfigError) as e:
        _config(tmp_path, text)
    msg = _message(e)
    for n in names:
        assert n in msg, f"{n!r} not in {msg!r}"


@pytest.mark.parametrize("text, option", [
    ("n_modes = 3\n", "n_modes"), ("alpha_points = 1\n", "alpha_points"), ("frequency_scale = -1.0\n", "frequency_scale"),
])
def test_toml_range_errors_name_the_setting(tmp_path, text, option):
    """Range errors are checked after the merge and name where the value came from: the file
    and key for a TOML value, the option spelling for a command-line value."""
    with pytest.raises(ConfigError) as e:
        _config(tmp_path, text)
    assert f"cfg.toml: {option}" in _message(e)
    value = text.split("=")[1].strip()
    with pytest.raises(ConfigError) as e:
        _config(tmp_path, "", "--" + option.replace("_", "-"), value)
    assert "--" + option.replace("_", "-") in _message(e)


def test_missing_config_file_names_the_option(tmp_path):
    with pytest.raises(ConfigError) as e:
        load_config(parse_args(["--config", str(tmp_path / "absent.toml")]))
    assert "--config" in _message(e) and "absent.toml" in str(e.value)


def test_config_error_is_a_value_error():
    assert issubclass(ConfigError, ValueError)


def test_frequency_scale_accepts_integer_in_toml(tmp_path):
    cfg = _config(tmp_path, "frequency_scale = 2\n")
    assert cfg.frequency_scale == 2.0 and isinstance(cfg.frequency_scale, float)


def test_truth_options(tmp_path):
    assert load_config(parse_args(["--no-truth"])).truth_models == ()
    cfg_file = tmp_path / "cfg.toml"
    cfg_file.write_text('truth_models = ["shell", "solid"]\ntruth_angles_deg = [30, 120.5]\n')
    cfg = load_config(parse_args(["--config", str(cfg_file)]))
    assert cfg.truth_models == ("shell", "solid") and cfg.truth_angles_deg == (30.0, 120.5)
    for text, key in (('truth_angles_deg = [200.0]\n', "truth_angles_deg"), ('truth_models = ["plate"]\n', "truth_models")):
        cfg_file.write_text(text)
        with pytest.raises(ConfigError, match=key):
            load_config(parse_args(["--config", str(cfg_file)]))
