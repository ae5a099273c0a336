"""Fault injection for the CLI fault tests: run a CLI's ``main`` in a child process (a kill must not
take the test process) with SIGKILL at the k-th call of a dotted callable.

The children are forked from one helper process per test process (a zygote) that imported the CLIs'
modules once (and, before the main job's first run, the modules its stages import on first use,
``Stage.modules``): a run costs its own work, not the 2–4 s of importing numpy, scipy, pandas,
matplotlib and the report again. Each child is a fresh copy of that process (nothing carries over
between runs); it installs the fault, then runs ``sys.exit(main(argv))`` as ``python -c`` would,
with its stdin on /dev/null and its stdout and stderr in files."""

import atexit
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PRELOADED = ("pipeline", "brm.__main__")  # the CLIs the fault tests drive

ZYGOTE = """
import functools, importlib, json, os, signal, sys
for name in sys.argv[1:]:
    importlib.import_module(name)


@functools.cache
def stage_modules():  # before the main job's first run: the modules its stages import on first use
    for stage in importlib.import_module("brm.pipeline").STAGES:
        for name in stage.modules:
            importlib.import_module(name)


def serve():
    \"\"\"Answer requests on stdin (one JSON line each) until EOF; returns the run request in a
    forked child. {"run": …} → the child's pid; {"wait": pid} → its wait status.\"\"\"
    while True:
        line = sys.stdin.readline()
        if not line:
            sys.exit(0)
        req = json.loads(line)
        if "wait" in req:
            reply = os.waitpid(req["wait"], 0)[1]
        else:
            if req["run"]["main"] == "pipeline":
                stage_modules()
            pid = os.fork()
            if pid == 0:
                return req["run"]
            reply = pid
        sys.stdout.write(json.dumps(reply) + "\\n")
        sys.stdout.flush()


run = serve()
os.chdir(run["cwd"])
os.environ.clear()
os.environ.update(run["env"])
for fd, path, flags in ((0, os.devnull, os.O_RDONLY), (1, run["stdout"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC),
                        (2, run["stderr"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC)):
    os.dup2(os.open(path, flags, 0o600), fd)
sys.stdin = open(os.devnull)
if run["rlimit_fsize"] is not None:
    import resource
    resource.setrlimit(resource.RLIMIT_FSIZE, (run["rlimit_fsize"], run["rlimit_fsize"]))
fault = run["kill"]  # "<dotted callable>@<k>": SIGKILL at its k-th call
if fault:
    target, at = fault.split("@")
    parts = target.split(".")
    for i in range(len(parts) - 1, 0, -1):
        try:
            owner = importlib.import_module(".".join(parts[:i]))
            break
        except ImportError:
            continue
    for attr in parts[i:-1]:
        owner = getattr(owner, attr)
    real, calls = getattr(owner, parts[-1]), [0]
    def hooked(*a, **k):
        calls[0] += 1
        if calls[0] == int(at):
            os.kill(os.getpid(), signal.SIGKILL)
        return real(*a, **k)
    setattr(owner, parts[-1], hooked)
sys.argv = ["-c", *run["args"]]
sys.exit(importlib.import_module(run["main"]).main(run["args"]))
"""


class _Zygote:
    """The helper process the runs are forked from, started on first use."""

    def __init__(self):
        self.proc, self.dir, self.n = None, None, 0

    def request(self, req: dict):
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        assert line, f"the fault-injection zygote died (exit {self.proc.poll()})"
        return json.loads(line)

    def stop(self):
        self.proc.stdin.close()  # the zygote leaves at end of input
        self.proc.wait(30)
        shutil.rmtree(self.dir, ignore_errors=True)

    def start(self, main_module: str, args, kill, rlimit_fsize) -> "ForkedRun":
        if self.proc is None:
            self.dir = tempfile.mkdtemp(prefix="brm-zygote-")
            self.proc = subprocess.Popen([sys.executable, "-c", ZYGOTE, *PRELOADED], cwd=REPO, text=True,
                                         env={**os.environ, "PYTHONPATH": str(REPO)},
                                         stdin=subprocess.PIPE, stdout=subprocess.PIPE)
            atexit.register(self.stop)
        self.n += 1
        paths = {k: os.path.join(self.dir, f"{self.n}.{k}") for k in ("stdout", "stderr")}
        pid = self.request({"run": {"main": main_module, "args": list(map(str, args)), "kill": kill,
                                    "rlimit_fsize": rlimit_fsize, "cwd": str(REPO),
                                    "env": {**os.environ, "PYTHONPATH": str(REPO)}, **paths}})
        return ForkedRun(self, pid, [sys.executable, "-c", main_module, *map(str, args)], paths)


_ZYGOTE = _Zygote()


class ForkedRun:
    """A run forked from the zygote, as far as the tests use subprocess.Popen: ``wait(timeout)``,
    ``returncode`` (−signal for a kill), ``stdout`` and ``stderr`` (text files, read after wait)."""

    def __init__(self, zygote: _Zygote, pid: int, args, paths: dict):
        self.zygote, self.pid, self.args, self.returncode = zygote, pid, args, None
        self.stdout, self.stderr = (open(paths[k], "a+") for k in ("stdout", "stderr"))
        self.stdout.seek(0), self.stderr.seek(0)

    def wait(self, timeout=None) -> int:
        if self.returncode is None:
            timer, fired = None, []
            if timeout is not None:  # the zygote waits without a limit: kill the run at the limit
                timer = threading.Timer(timeout, lambda: (fired.append(True), os.kill(self.pid, signal.SIGKILL)))
                timer.start()
            status = self.zygote.request({"wait": self.pid})
            if timer is not None:
                timer.cancel()
            if fired:
                raise subprocess.TimeoutExpired(self.args, timeout)
            self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode


def drive(main_module: str, args, kill=None, rlimit_fsize=None, timeout=120):
    """``main_module.main(args)`` in a child process (``kill``: ``"<dotted callable>@<k>"``;
    ``rlimit_fsize``: a file-size limit, bytes); the CompletedProcess (text)."""
    run = _ZYGOTE.start(main_module, args, kill, rlimit_fsize)
    run.wait(timeout)
    with run.stdout, run.stderr:
        return subprocess.CompletedProcess(run.args, run.returncode, run.stdout.read(), run.stderr.read())


def popen(main_module: str, args) -> ForkedRun:
    """``main_module.main(args)`` started in a child process (text output files)."""
    return _ZYGOTE.start(main_module, args, None, None)


def _snapshot(out: Path, files) -> dict:
    return {f: (out / f).read_bytes() for f in files}


def check_one_transaction(main, main_module: str, out: Path, old, new, files) -> None:
    """A CLI's output set is replaced whole and its leftovers cleaned: ``main(old)`` writes
    ``files`` into ``out``; ``new`` killed (SIGKILL) just before its generation is renamed
    leaves every file of the old run; ``main(new)`` then writes the new set whole (each file
    differs from the old) and leaves no stage and one previous generation behind."""
    assert main([*old, "--out", str(out)]) == 0
    before = _snapshot(out, files)
    r = drive(main_module, [*new, "--out", out], kill="os.rename@1")
    assert r.returncode == -9, r.stderr
    assert _snapshot(out, files) == before
    assert [p for p in out.iterdir() if p.name.endswith(".tmp")]  # the killed run's stage
    assert main([*new, "--out", str(out)]) == 0
    after = _snapshot(out, files)
    assert all(after[f] != before[f] for f in files), [f for f in files if after[f] == before[f]]
    names = [p.name for p in out.iterdir()]
    assert not [n for n in names if n.endswith(".tmp")], names
    assert len([n for n in names if ".g" in n and not n.startswith(".lock")]) == 2, names
