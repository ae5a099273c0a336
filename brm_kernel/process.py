"""Worker processes: started from a server that has imported what they need, and not outliving
the process that started them."""

import ctypes
import ctypes.util
import multiprocessing
import multiprocessing.forkserver
import signal
import sys

PR_SET_PDEATHSIG = 1  # linux/prctl.h


def die_with_parent() -> None:
    """Ask the kernel to SIGKILL this process when its parent dies (Linux prctl PR_SET_PDEATHSIG);
    elsewhere a no-op. For a pool's ``initializer``: a killed run leaves no worker computing on."""
    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)


def worker_context(preload=()) -> multiprocessing.context.BaseContext:
    """The forkserver start method (workers forked from a clean server process, not from this
    one with its thread pools) with the server started now: it imports the modules named in
    ``preload`` in its own process, beside this one's work, and every worker forked from it
    starts with them imported. A server already running (started earlier in this process) is
    reused as it is. The server and its workers ignore Ctrl-C (SIGINT): this process handles it
    and stops them, so none prints a traceback of its own."""
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(list(preload))
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited by the server at its start
    except ValueError:  # not the main thread: signals are the main thread's
        previous = None
    try:
        multiprocessing.forkserver.ensure_running()
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    return context
