"""File modes of what the project writes: the mode an ordinary open() gives under the caller's
umask (0o644 under 022, 0o600 under 077; directories 0o755 / 0o700), never mkstemp's private
0o600 whatever the umask — a modal set (plain and in a generation), every set export, and the
output of python -m modal_data export (issue 19 item 1)."""

import os
import subprocess
import sys

import pytest

from brm_kernel.atomic import output_set
from tests.brm_kernel.test_atomic import _assert_umask_modes, umask  # noqa: F401 (fixture)


def test_modal_set_files_get_the_umask_mode(tmp_path, umask, fe_set):
    from modal_data.io import write_modal_set
    write_modal_set(tmp_path, fe_set)
    (tmp_path / "run").mkdir()
    with output_set(tmp_path / "run") as d:
        write_modal_set(d, fe_set)
    _assert_umask_modes(tmp_path, umask)


def test_exports_get_the_umask_mode(tmp_path, umask, fe_set):
    from modal_data.formats import export
    from tests.fixtures.extras import writable_formats
    for fmt in writable_formats(needs_fe_model=False):
        export(fe_set, fmt, tmp_path, damping_ratio=0.01)
    _assert_umask_modes(tmp_path, umask)


def test_cli_output_gets_the_umask_mode(tmp_path, umask, written_fe_set):
    from tests.fixtures.extras import every_format_option
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "modal_data", "export", str(written_fe_set),
                        "--format", every_format_option(needs_fe_model=False),
                        "--out", str(out)], capture_output=True, text=True, preexec_fn=lambda: os.umask(umask))
    assert r.returncode == 0, r.stderr
    _assert_umask_modes(out, umask)
