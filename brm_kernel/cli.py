"""The command-line error contract shared by every CLI of the project (``pipeline.py``,
``python -m modal_data``, ``python -m brm_dyn``): exit codes and one line on stderr, never a
traceback on the terminal.

=====  ==========================================================================
code   meaning
=====  ==========================================================================
0      success
1      a self-check failed (the CLI returns it; the output shows which)
2      bad input: one line naming the option, key or file, the value and the allowed range
       (every :class:`brm_kernel.errors.InputError`, and the CLI's own input-error classes)
70     internal error (a bug): one line plus the path of a log file holding the traceback
74     I/O or environment failure (disk full, read-only file system, file-size limit,
       permission, out of memory): one line naming the path and the reason
=====  ==========================================================================

It lives in ``modal_data`` because that is the one package every layer may import.
"""

import argparse
import errno
import os
import re
import signal
import sys
import tempfile
import time
import traceback
from pathlib import Path

from brm_kernel.errors import InputError

EXIT_OK, EXIT_CHECK_FAILED, EXIT_BAD_INPUT = 0, 1, 2
EXIT_INTERNAL, EXIT_IO = 70, 74  # sysexits.h EX_SOFTWARE, EX_IOERR
EXIT_INTERRUPTED = 130  # 128 + SIGINT, the shell's convention


def describe_os_error(e: OSError) -> str:
    """``<path>: <reason> (<ERRNO>)`` for an OSError, e.g. ``out/modal: No space left on device (ENOSPC)``."""
    path = e.filename if e.filename is not None else "<no path given>"
    if e.filename2 is not None:
        path = f"{path} -> {e.filename2}"
    code = errno.errorcode.get(e.errno, "") if e.errno is not None else ""
    reason = e.strerror or str(e) or type(e).__name__
    return f"{path}: {reason}" + (f" ({code})" if code else "")


def _first_line(e: BaseException) -> str:
    text = str(e).strip()
    return text.splitlines()[0] if text else type(e).__name__


def interrupted(e: BaseException) -> bool:
    """True if ``e`` is Ctrl-C (KeyboardInterrupt) or the ImportError it becomes when it arrives
    while a C extension module initializes (``initialization failed``, raised from it: e.g.
    matplotlib's ft2font). Any other exception, even one raised while Ctrl-C was handled, is not:
    it is a failure of its own and keeps its log."""
    if isinstance(e, KeyboardInterrupt):
        return True
    cause = e.__cause__ or (None if e.__suppress_context__ else e.__context__)
    return isinstance(e, ImportError) and isinstance(cause, KeyboardInterrupt)


def log_name(prog: str) -> str:
    """The traceback log's file name for ``prog``: its first word without ``python -m`` and
    ``.py`` (``brm_dyn freefree`` -> ``brm_dyn-error.log``, ``pipeline.py`` -> ``pipeline-error.log``)."""
    words = prog.removeprefix("python -m ").split()
    tool = Path(words[0] if words else "brm").stem
    return re.sub(r"[^A-Za-z0-9_.-]", "_", tool) + "-error.log"


def _write_log(prog: str, log_dir) -> Path | None:
    """Append the current exception's traceback, under a line with the time, pid and ``prog``,
    to ``log_dir/<log_name(prog)>``; ``log_dir`` is created if missing (it is the run's --out).
    The rule when it cannot be created or written (or is None): the same name in the system
    temp directory. None if neither can be written."""
    stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
    entry = f"=== {stamp} pid {os.getpid()}: {prog}\n{traceback.format_exc()}"
    for d in ([Path(log_dir)] if log_dir is not None else []) + [Path(tempfile.gettempdir())]:
        try:
            d.mkdir(parents=True, exist_ok=True)
            path = d / log_name(prog)
            with open(path, "a") as f:
                f.write(entry)
            return path.resolve()
        except OSError:
            continue
    return None


def run_cli(prog: str, body, *, input_errors: tuple = (), log_dir=None) -> int:
    """Call ``body()`` (returning an exit code) and turn every exception into the code of the
    table above and one line ``<prog>: error: …`` on stderr. ``input_errors``: further bad-input
    exception classes of the caller, beyond the project's InputError family; ``log_dir``:
    where an internal error's traceback goes, created if missing (the run's --out; default
    and fallback: the temp directory; :func:`_write_log`).

    SIGXFSZ is ignored so that exceeding the file-size limit (RLIMIT_FSIZE) is an EFBIG write
    error naming the file, not a silent kill."""
    try:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    except ValueError:  # not the main thread: the embedding program owns the signals
        pass
    bad_input = (InputError, *input_errors)
    try:
        return body()
    except bad_input as e:
        print(f"{prog}: error: {_first_line(e)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as e:
        print(f"{prog}: I/O error: {describe_os_error(e)}", file=sys.stderr)
        return EXIT_IO
    except MemoryError as e:
        why = _first_line(e) if str(e).strip() else "reduce the mesh, modes or angles"
        print(f"{prog}: environment error: out of memory: {why}", file=sys.stderr)
        return EXIT_IO
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as e:
        if interrupted(e):
            print(f"{prog}: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        log = _write_log(prog, log_dir)
        where = f"traceback in {log}" if log is not None else "the traceback could not be written anywhere"
        print(f"{prog}: internal error: {type(e).__name__}: {_first_line(e)} ({where})", file=sys.stderr)
        return EXIT_INTERNAL


class ArgumentParser(argparse.ArgumentParser):
    """argparse with the contract's bad-input line: ``<prog>: error: <message> (see --help)``
    and exit 2, instead of the usage block and the message (argparse makes its subparsers of
    the same class)."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see --help)\n")
