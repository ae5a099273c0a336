"""The formats registry: a toy format registered here (and only here) reaches ``export()``,
``read_set()``, ``--format`` / ``--export`` and both commands' help, touching no other file."""

import json
from pathlib import Path

import pytest

from brm.__main__ import main
from modal_data import ModalDataError
from modal_data.formats import (FORMATS, Format, export, format_names, parse_formats, read_set, register_format,
                                unregister_format)

TOY_DESCRIPTION = "toy: frequencies as one JSON list"


def _write_toy(modal_set, out_dir, *, damping_ratio=None, fe_matrices=None):
    path = Path(out_dir) / f"{modal_set.name}.toy.json"
    path.write_text(json.dumps([float(f) for f in modal_set.frequencies_hz]))
    return [path]


@pytest.fixture
def toy():
    fmt = register_format(Format("toy", (".toy.json",), _write_toy, None, False, TOY_DESCRIPTION))
    yield fmt
    unregister_format("toy")


def test_the_builtin_formats_in_order():
    assert format_names() == ("op4", "dmig", "mat", "extse", "mbdyn", "uff", "vtu", "exudyn")
    assert format_names(needs_fe_model=False) == format_names()[:-1]


def test_a_registered_format_reaches_export_and_parse(toy, fe_set, tmp_path):
    assert parse_formats("all")[-1] == "toy" and parse_formats("toy,op4") == ("op4", "toy")
    (path,) = export(fe_set, "toy", tmp_path)
    assert json.loads(path.read_text()) == fe_set.frequencies_hz.tolist()


def test_a_registered_format_reaches_both_commands_help(toy, capsys):
    for command in ("export", "run"):
        with pytest.raises(SystemExit) as info:
            main([command, "--help"])
        assert info.value.code == 0
        out = capsys.readouterr().out
        assert "toy" in out and TOY_DESCRIPTION in out, command


def test_a_registered_format_reaches_the_export_command(toy, written_fe_set, tmp_path, capsys):
    assert main(["export", str(written_fe_set), "--format", "toy", "--out", str(tmp_path / "x")]) == 0
    assert capsys.readouterr().out.split() == [str(tmp_path / "x" / f"{written_fe_set.stem}.toy.json")]


def test_a_format_that_needs_the_fe_model_is_not_offered_to_a_set_alone(toy, written_fe_set, tmp_path, capsys):
    register_format(Format("toyfe", (".toyfe",), _write_toy, None, True, "needs K and M"))
    try:
        assert "toyfe" in parse_formats("all") and "toyfe" not in parse_formats("all", allowed=format_names(
            needs_fe_model=False))
        with pytest.raises(ModalDataError, match="toyfe needs the FE model"):
            export(read_set(written_fe_set, body="transmitter"), "toyfe", tmp_path)
        assert main(["export", str(written_fe_set), "--format", "toyfe", "--out", str(tmp_path)]) == 2
        assert "'toyfe' is not allowed" in capsys.readouterr().err
    finally:
        unregister_format("toyfe")


def test_a_registered_reader_reaches_read_set(fe_set, tmp_path):
    register_format(Format("toyread", (".toyread",), _write_toy, lambda path, **_: fe_set, False, "toy reader"))
    try:
        (tmp_path / "a.toyread").write_text("")
        assert read_set(tmp_path / "a.toyread", body="transmitter") is fe_set
    finally:
        unregister_format("toyread")
    with pytest.raises(ModalDataError, match=r"suffix '\.toyread' is not allowed; allowed: \.json, \.asm, \.bdf"):
        read_set(tmp_path / "a.toyread", body="transmitter")


@pytest.mark.parametrize("name, suffixes, why", [
    ("op4", (".x",), "taken"), ("all", (".x",), "taken"), ("a,b", (".x",), "comma"), ("mine", (".op4",), "read by"),
])
def test_a_clashing_registration_is_refused(name, suffixes, why):
    with pytest.raises(ValueError, match=why):
        register_format(Format(name, suffixes, _write_toy, read_set, False, "clash"))
    assert "mine" not in FORMATS
