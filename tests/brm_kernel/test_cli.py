"""brm_kernel.cli.run_cli: every exception becomes its exit code and one line on stderr."""

import errno

import pytest

from brm_kernel.cli import EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_IO, describe_os_error, log_name, run_cli
from brm_kernel.errors import ModalDataError, OutputInUseError


class MyInputError(ValueError):
    pass


def _raise(e):
    def body():
        raise e
    return body


@pytest.mark.parametrize("exc, code, fragment", [
    (MyInputError("--n-modes = 0 is not allowed; allowed: 5..50"), EXIT_BAD_INPUT, "error: --n-modes = 0"),
    (ModalDataError("M_AR", "is not symmetric", file="x.json"), EXIT_BAD_INPUT, "error: x.json: M_AR: is not symmetric"),
    (OutputInUseError("out", "pid 1 started 2026"), EXIT_BAD_INPUT, "out is in use by pid 1"),
    (OSError(errno.ENOSPC, "No space left on device", "out/modal/a.npz"), EXIT_IO,
     "I/O error: out/modal/a.npz: No space left on device (ENOSPC)"),
    (OSError(errno.EROFS, "Read-only file system", "out"), EXIT_IO, "out: Read-only file system (EROFS)"),
    (OSError(errno.EFBIG, "File too large", "out/report/a.png"), EXIT_IO, "File too large (EFBIG)"),
    (PermissionError(errno.EACCES, "Permission denied", "out"), EXIT_IO, "Permission denied (EACCES)"),
    (MemoryError(), EXIT_IO, "out of memory"),
    (ValueError("numpy said no"), EXIT_INTERNAL, "internal error: ValueError: numpy said no"),
    (RecursionError("deep"), EXIT_INTERNAL, "internal error: RecursionError"),
    (KeyError("k"), EXIT_INTERNAL, "internal error: KeyError"),
])
def test_exception_to_exit_code_and_one_line(tmp_path, capsys, exc, code, fragment):
    assert run_cli("prog", _raise(exc), input_errors=(MyInputError,), log_dir=tmp_path) == code
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1 and "Traceback" not in err
    logs = list(tmp_path.glob("prog-error.log"))
    assert len(logs) == (code == EXIT_INTERNAL)
    if logs:
        assert str(logs[0]) in err and "Traceback (most recent call last)" in logs[0].read_text()


def test_success_and_self_check_codes_pass_through():
    assert run_cli("prog", lambda: 0) == 0 and run_cli("prog", lambda: 1) == 1


def test_log_goes_into_a_missing_out_directory(tmp_path, capsys):
    out = tmp_path / "new" / "out"
    assert run_cli("brm_dyn freefree", _raise(TypeError("bug")), log_dir=out) == EXIT_INTERNAL
    assert run_cli("brm_dyn freefree", _raise(KeyError("again")), log_dir=out) == EXIT_INTERNAL
    log = out / "brm_dyn-error.log"
    assert f"traceback in {log}" in capsys.readouterr().err
    text = log.read_text()  # appended: both tracebacks, each under its header line
    assert text.count("=== ") == 2 and "TypeError: bug" in text and "KeyError: 'again'" in text


def test_log_falls_back_to_the_temp_directory(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    (tmp_path / "a_file").write_text("")
    assert run_cli("prog", _raise(TypeError("bug")), log_dir=tmp_path / "a_file" / "out") == EXIT_INTERNAL
    assert (tmp_path / "prog-error.log").is_file()


@pytest.mark.parametrize("prog, name", [("python -m brm_dyn", "brm_dyn-error.log"),
                                        ("brm_dyn freefree", "brm_dyn-error.log"),
                                        ("pipeline.py", "pipeline-error.log"),
                                        ("modal_data export", "modal_data-error.log")])
def test_log_name_has_no_space(prog, name):
    assert log_name(prog) == name


def test_os_error_without_path_says_so():
    assert describe_os_error(OSError(errno.ENOSPC, "No space left on device")) == \
        "<no path given>: No space left on device (ENOSPC)"


def _import_interrupted():
    """An ImportError caused by Ctrl-C, as a C extension's module initialization raises it."""
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt as interrupt:
        raise ImportError("initialization failed") from interrupt


def test_ctrl_c_inside_an_extension_import_is_an_interrupt_not_an_internal_error(tmp_path, capsys):
    """matplotlib's ft2font interrupted by Ctrl-C while it initializes raised ImportError
    "initialization failed" (from the KeyboardInterrupt): exit 130 and one line, no log; an
    ImportError of its own is still an internal error."""
    from brm_kernel.cli import EXIT_INTERRUPTED, interrupted

    assert run_cli("prog", _import_interrupted, log_dir=tmp_path) == EXIT_INTERRUPTED
    assert capsys.readouterr().err == "prog: interrupted\n" and not list(tmp_path.iterdir())
    assert run_cli("prog", _raise(ImportError("no module named x")), log_dir=tmp_path) == EXIT_INTERNAL
    assert not interrupted(ValueError("x")) and interrupted(KeyboardInterrupt())


def _cleanup_fails_after_ctrl_c():
    try:
        raise KeyboardInterrupt
    finally:
        {}["missing"]  # a bug in the cleanup that runs on Ctrl-C


def test_a_bug_in_the_cleanup_after_ctrl_c_is_an_internal_error_with_its_log(tmp_path, capsys):
    assert run_cli("prog", _cleanup_fails_after_ctrl_c, log_dir=tmp_path) == EXIT_INTERNAL
    err = capsys.readouterr().err
    assert "internal error: KeyError" in err and (tmp_path / "prog-error.log").exists()
