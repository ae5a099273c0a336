"""The main job under faults: kill -9 at many points of the modal-file and report stages, a
full disk (small tmpfs), a read-only file system, a file-size limit and a second run on the
same --out. Each case asserts the exit code, the one-line message and that the modal and the
report directories are each a whole old or a whole new version.

Old = ``--n-modes 5 --alpha-points 3``, new = ``--n-modes 6 --alpha-points 5`` (both beam,
coarse): every modal and report file differs between them. Runs with a fault are subprocesses
(a kill must not take the test process); the runs are beam-only, so the attachment fit (solid
only) does not run in them.
"""

import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

import pipeline
from modal_data import read_collection
from brm_kernel.atomic import exclusive_lock
from tests.fixtures.outputs import without_wall_time
from modal_data.validate import validate

REPO = Path(pipeline.__file__).resolve().parent
# the studies write no file of their own: an atomicity test runs only the stages that write
BASE = ["--models", "beam", "--mesh", "coarse", "--quiet", "--skip", "convergence,control,truth"]
OLD = [*BASE, "--n-modes", "5", "--alpha-points", "3"]
NEW = [*BASE, "--n-modes", "6", "--alpha-points", "5"]

DRIVER = """
import os, signal, sys
import pipeline
fault = os.environ.get("BRM_TEST_KILL")  # "<dotted callable>@<k>": SIGKILL at its k-th call
if fault:
    import importlib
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
sys.exit(pipeline.main(sys.argv[1:]))
"""


def _snapshot(d: Path) -> dict:
    """{file name: bytes} of a directory (the report without its wall-time table)."""
    return {p.name: without_wall_time(p.name, p.read_bytes()) for p in sorted(d.iterdir())}


def _drive(out: Path, args, kill=None, rlimit_fsize=None, timeout=120):
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    if kill:
        env["BRM_TEST_KILL"] = kill

    def limits():
        if rlimit_fsize is not None:
            import resource
            resource.setrlimit(resource.RLIMIT_FSIZE, (rlimit_fsize, rlimit_fsize))
    return subprocess.run([sys.executable, "-c", DRIVER, "--out", str(out), *args], env=env, cwd=REPO,
                          capture_output=True, text=True, timeout=timeout, preexec_fn=limits)


@pytest.fixture(scope="module")
def versions(tmp_path_factory):
    """The old and the new output ({"old"|"new": {"modal"|"report": snapshot}}) and the old tree."""
    refs = {}
    for label, args in (("old", OLD), ("new", NEW)):
        out = tmp_path_factory.mktemp(label)
        r = _drive(out, args)
        assert r.returncode == 0, r.stderr
        refs[label] = {part: _snapshot(out / part) for part in ("modal", "report")}
        refs[f"{label}_tree"] = out
    for part in ("modal", "report"):
        assert refs["old"][part].keys() <= refs["new"][part].keys()
        differ = {k for k in refs["old"][part] if refs["old"][part][k] != refs["new"][part][k]}
        assert differ >= {"transmitter.beam.json", "transmitter.beam.npz", "report.md", "freefree_beam.csv"} & \
            refs["old"][part].keys(), part  # the thesis set is the same in both
    return refs


def _fresh_old(versions, dest: Path) -> Path:
    out = dest / "out"
    shutil.copytree(versions["old_tree"], out, symlinks=True)
    (out / ".lock").unlink(missing_ok=True)
    return out


def _assert_whole(out: Path, versions) -> dict:
    """Each of modal/ and report/ is exactly the old or the new version; returns which."""
    which = {}
    for part in ("modal", "report"):
        snap = _snapshot(out / part)
        match = [v for v in ("old", "new") if snap == versions[v][part]]
        assert match, f"{part}/ is neither the whole old nor the whole new version: {sorted(snap)}"
        which[part] = match[0]
    for p in (out / "modal").glob("*.*.json"):
        assert not [f for f in validate(p) if f.severity == "error"], p
    read_collection(out / "modal" / "thesis.json")
    return which


def _one_line(stderr: str) -> str:
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]


# kill -9 at the k-th call of each step the writers take (counts before the control section's
# two CSVs were added to the report; they add to the report stage's; a run of NEW made 44 fsyncs, 13
# replaces, 2 renames, 2 symlinks). Modal stage: fsync 1-15 stage the set files (replace 1-11
# moves them into the generation), fsync 16-28 flush the generation, rename 1 names it,
# symlink 1 + replace 12 swap the link. Report stage: its CSVs and PNGs are written (to_csv,
# savefig), fsync 29-43 flush them, rename 2, symlink 2 + replace 13 swap its link.
KILL_POINTS = ["os.fsync@1", "os.replace@3", "os.replace@9", "os.fsync@20", "os.rename@1", "os.symlink@1",
               "os.replace@12", "pandas.DataFrame.to_csv@4", "matplotlib.figure.Figure.savefig@2",
               "os.fsync@35", "os.rename@2", "os.symlink@2", "os.replace@13"]


@pytest.mark.parametrize("kill", KILL_POINTS)
def test_kill_leaves_whole_old_or_whole_new(tmp_path, versions, kill):
    out = _fresh_old(versions, tmp_path)
    r = _drive(out, NEW, kill=kill)
    assert r.returncode == -signal.SIGKILL, r.stderr
    which = _assert_whole(out, versions)
    modal_swapped = KILL_POINTS.index(kill) > KILL_POINTS.index("os.replace@12")
    assert which == {"modal": "new" if modal_swapped else "old", "report": "old"}


def test_a_run_after_a_kill_cleans_up_and_succeeds(tmp_path, versions):
    out = _fresh_old(versions, tmp_path)
    assert _drive(out, NEW, kill="os.fsync@35").returncode == -signal.SIGKILL
    assert any(p.name.endswith(".tmp") for p in out.iterdir())  # the killed run's half generation
    assert _drive(out, NEW).returncode == 0
    assert _assert_whole(out, versions) == {"modal": "new", "report": "new"}
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]
    assert len([p for p in out.iterdir() if p.name.startswith(".modal.")]) <= 2


@pytest.fixture
def tmpfs(tmp_path):
    """A tmpfs at tmp_path/mnt, 16 MiB: room for the old tree (its web page inlines plotly.js) and the
    filler (skipped where mounting is not allowed)."""
    mnt = tmp_path / "mnt"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=16m", "tmpfs", str(mnt)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here")
    yield mnt
    subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


@pytest.mark.parametrize("free_kib", [40, 250])  # full in the modal stage / in the report stage
def test_disk_full(tmpfs, versions, free_kib):
    out = tmpfs / "out"
    shutil.copytree(versions["old_tree"], out, symlinks=True)
    st = os.statvfs(tmpfs)
    filler = st.f_bavail * st.f_frsize - free_kib * 1024
    (tmpfs / "filler").write_bytes(b"\0" * max(filler, 0))
    r = _drive(out, NEW)
    assert r.returncode == 74
    line = _one_line(r.stderr)
    assert "No space left on device (ENOSPC)" in line and str(out) in line
    assert _assert_whole(out, versions)["report"] == "old"
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]


def test_read_only_file_system(tmpfs, versions):
    out = tmpfs / "out"
    shutil.copytree(versions["old_tree"], out, symlinks=True)
    subprocess.run(["mount", "-o", "remount,ro", str(tmpfs)], check=True)
    r = _drive(out, NEW)
    assert r.returncode == 74
    line = _one_line(r.stderr)
    assert "Read-only file system (EROFS)" in line and str(out) in line
    assert _assert_whole(out, versions) == {"modal": "old", "report": "old"}


def test_file_size_limit(tmp_path, versions):
    out = _fresh_old(versions, tmp_path)
    r = _drive(out, NEW, rlimit_fsize=64 * 1024)  # the PNGs are larger
    assert r.returncode == 74
    line = _one_line(r.stderr)
    assert "File too large (EFBIG)" in line and str(out) in line
    assert _assert_whole(out, versions)["report"] == "old"


def test_second_run_on_a_locked_out_is_refused_at_once(tmp_path, capsys):
    with exclusive_lock(tmp_path):
        assert pipeline.main(["--out", str(tmp_path), *NEW]) == 2
    line = _one_line(capsys.readouterr().err)
    assert f"is in use by pid {os.getpid()} started" in line and str(tmp_path) in line
    assert sorted(p.name for p in tmp_path.iterdir()) == [".lock"]


def test_two_concurrent_runs(tmp_path, versions):
    """Two processes on one --out: one runs, the other is refused (exit 2) or runs after it;
    the output is one whole version."""
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    procs = [subprocess.Popen([sys.executable, "-c", DRIVER, "--out", str(out), *NEW], env=env, cwd=REPO,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [(p.wait(120), p.stderr.read()) for p in procs]
    codes = sorted(c for c, _ in results)
    assert codes in ([0, 0], [0, 2]), results
    for code, err in results:
        if code == 2:
            assert "is in use by pid" in _one_line(err)
    assert _assert_whole(out, versions) == {"modal": "new", "report": "new"}
