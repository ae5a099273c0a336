"""``python -m modal_data export``: every format written for a set and for a collection;
bad input exits 2 with one line."""

import subprocess
import sys
from pathlib import Path

import pytest

from modal_data import write_collection
from brm.__main__ import main
from modal_data.thesis_sets import THESIS_DESCRIPTION, thesis_modal_sets
from tests.fixtures.extras import HAVE_PYYETI, every_format_option

REPO = Path(__file__).resolve().parents[3]


def test_export_all_formats_of_a_set(written_fe_set, tmp_path, capsys):
    assert main(["export", str(written_fe_set), "--format", every_format_option(needs_fe_model=False),
                 "--out", str(tmp_path / "x"), "--damping-ratio", "0.01"]) == 0
    names = sorted(p.name for p in (tmp_path / "x").iterdir() if not p.name.startswith("."))  # not the lock, generation
    stem = written_fe_set.stem
    extse = ("extse.asm", "extse.pch", "extse.op4") if HAVE_PYYETI else ()
    assert names == sorted(f"{stem}.{s}" for s in ("op4", "binary.op4", "dmig", "mat", *extse, "fem", "uff", "pvd",
                                                   "modes"))
    assert len(capsys.readouterr().out.splitlines()) == 4 + len(extse) + 1 + 1 + 1 + 4  # CB, extse, fem, uff, pvd, 4 modes


@pytest.mark.parametrize("args, text", [
    (["--format", "stl"], "--format: 'stl' is not allowed"),
    (["--format", ""], "--format: is empty"),
])
def test_bad_format_exits_2(written_fe_set, tmp_path, capsys, args, text):
    assert main(["export", str(written_fe_set), *args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and text in err[0], err


def test_thesis_set_cannot_be_a_craig_bampton_model(tmp_path, capsys):
    coll = write_collection(tmp_path / "thesis.json", THESIS_DESCRIPTION, thesis_modal_sets())
    assert main(["export", str(coll), "--format", "op4", "--out", str(tmp_path / "x")]) == 2
    assert "a Craig–Bampton model needs all 6 DOF at A" in capsys.readouterr().err


def test_subprocess_missing_file_exits_2(tmp_path):
    r = subprocess.run([sys.executable, "-m", "modal_data", "export", str(tmp_path / "no.json"), "--format", "mat",
                        "--out", str(tmp_path)], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "does not exist" in r.stderr


def test_a_craig_bampton_file_is_pointed_to_the_right_tool(tmp_path, written_fe_set, capsys):
    op4 = tmp_path / "x.op4"
    op4.write_bytes(b"")
    assert main(["export", str(op4), "--format", "dmig", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "takes a modal-set or collection JSON, not a .op4 file" in err[0]
    assert "python -m brm freefree" in err[0] and "UTF-8" not in err[0]


def test_export_replaced_whole_and_leftovers_cleaned(written_fe_set, tmp_path):
    """Issue 22 item 4: an export killed between its renames left new files beside old ones."""
    from tests.fault_injection import check_one_transaction
    stem = written_fe_set.stem
    base = ["export", str(written_fe_set), "--format", "op4,dmig,mat"]
    check_one_transaction(main, "brm.__main__", tmp_path / "x", [*base, "--damping-ratio", "0.01"],
                          [*base, "--damping-ratio", "0.02"], [f"{stem}.{s}" for s in ("op4", "dmig", "mat")])
