"""Fault injection for the CLI fault tests: run a CLI's ``main`` in a subprocess (a kill must not
take the test process) with SIGKILL at the k-th call of a dotted callable."""

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

DRIVER = """
import importlib, os, signal, sys
fault = os.environ.get("BRM_TEST_KILL")  # "<dotted callable>@<k>": SIGKILL at its k-th call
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
sys.exit(importlib.import_module(os.environ["BRM_TEST_MAIN"]).main(sys.argv[1:]))
"""


def drive(main_module: str, args, kill=None, rlimit_fsize=None, timeout=120):
    """``main_module.main(args)`` in a subprocess (``kill``: ``"<dotted callable>@<k>"``;
    ``rlimit_fsize``: a file-size limit, bytes); the CompletedProcess (text)."""
    env = {**os.environ, "PYTHONPATH": str(REPO), "BRM_TEST_MAIN": main_module}
    if kill:
        env["BRM_TEST_KILL"] = kill

    def limits():
        if rlimit_fsize is not None:
            import resource
            resource.setrlimit(resource.RLIMIT_FSIZE, (rlimit_fsize, rlimit_fsize))
    return subprocess.run([sys.executable, "-c", DRIVER, *map(str, args)], env=env, cwd=REPO,
                          capture_output=True, text=True, timeout=timeout, preexec_fn=limits)


def popen(main_module: str, args) -> subprocess.Popen:
    """``main_module.main(args)`` started in a subprocess (text pipes)."""
    env = {**os.environ, "PYTHONPATH": str(REPO), "BRM_TEST_MAIN": main_module}
    return subprocess.Popen([sys.executable, "-c", DRIVER, *map(str, args)], env=env, cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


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
