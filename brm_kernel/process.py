"""Worker processes: started from a server that has imported what they need, and not outliving
the process that started them."""

import ctypes
import ctypes.util
import multiprocessing
import multiprocessing.forkserver
import os
import signal
import sys
from contextlib import contextmanager

PR_SET_PDEATHSIG = 1  # linux/prctl.h
# each worker's BLAS and OpenMP pools, and those of the process that started them while they run:
# one thread (the parallelism is across the processes; more threads per process only contend for
# the cores)
WORKER_THREADS = {name: "1" for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}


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
    and stops them, so none prints a traceback of its own. They run their thread pools on one
    thread each (WORKER_THREADS) unless the environment sets any of those variables (then the
    environment decides, as in :func:`one_thread_beside_workers`); call it on the main thread."""
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(list(preload))
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)  # inherited by the server at its start
    except ValueError:  # not the main thread: signals are the main thread's
        previous = None
    injected = {} if _counts_set() else WORKER_THREADS  # the server's environment, not this process's
    os.environ.update(injected)
    try:
        multiprocessing.forkserver.ensure_running()
    finally:
        for name in injected:
            del os.environ[name]
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    return context


def _counts_set() -> bool:
    """Whether the environment sets any of WORKER_THREADS' counts: then it decides them alone."""
    return any(name in os.environ for name in WORKER_THREADS)


@contextmanager
def one_thread_beside_workers():
    """This process's BLAS and OpenMP pools on one thread while the block runs (the process that
    works beside its workers), unless the environment sets the counts (WORKER_THREADS)."""
    if _counts_set():
        yield
        return
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        yield
