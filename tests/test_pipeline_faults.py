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
from tests.fault_injection import REPO, drive, popen

# the studies write no file of their own: an atomicity test runs only the stages that write
BASE = ["--models", "beam", "--mesh", "coarse", "--quiet", "--skip", "convergence,control,truth"]
OLD = [*BASE, "--n-modes", "5", "--alpha-points", "3"]
NEW = [*BASE, "--n-modes", "6", "--alpha-points", "5"]


def _snapshot(d: Path) -> dict:
    """{file name: bytes} of a directory (the report without its wall-time table)."""
    return {p.name: without_wall_time(p.name, p.read_bytes()) for p in sorted(d.iterdir())}


def _drive(out: Path, args, kill=None, rlimit_fsize=None, timeout=120):
    return drive("pipeline", ["--out", out, *args], kill, rlimit_fsize, timeout)


@pytest.fixture(scope="module")
def versions(tmp_path_factory):
    """The old and the new output ({"old"|"new": {"modal"|"report": snapshot}}) and the old tree,
    each from a fresh ``python pipeline.py`` (not the zygote): the forked runs compared with them
    must write what a fresh process writes."""
    refs = {}
    for label, args in (("old", OLD), ("new", NEW)):
        out = tmp_path_factory.mktemp(label)
        r = subprocess.run([sys.executable, "pipeline.py", "--out", str(out), *args], cwd=REPO, capture_output=True,
                           text=True, timeout=300)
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


# kill -9 at the k-th call of each step the writers take (a run of NEW over the old tree made 44
# fsyncs, 12 replaces, 1 rename, 1 symlink). The whole run is one generation (OUT/current):
# fsync 1-15 stage the set files (replace 1-11 move them into the generation's modal/), the
# report's CSVs, PNGs and index.html are written (to_csv, savefig), fsync 16-43 flush the generation,
# rename 1 names it, symlink 1 + replace 12 swap OUT/current, fsync 44 flushes OUT.
KILL_POINTS = ["os.fsync@1", "os.replace@3", "os.replace@9", "os.fsync@20", "pandas.DataFrame.to_csv@4",
               "matplotlib.figure.Figure.savefig@2", "os.fsync@35", "os.rename@1", "os.symlink@1",
               "os.replace@12", "os.fsync@44"]


@pytest.mark.parametrize("kill", KILL_POINTS)
def test_kill_leaves_whole_old_or_whole_new(tmp_path, versions, kill):
    """Item 3: modal/ and report/ are of one run, the old or the new, at every kill point
    (before the output directory was one transaction, a kill between the modal and the report
    swap left the new modal/ beside the old report/)."""
    out = _fresh_old(versions, tmp_path)
    r = _drive(out, NEW, kill=kill)
    assert r.returncode == -signal.SIGKILL, r.stderr
    which = _assert_whole(out, versions)
    swapped = KILL_POINTS.index(kill) > KILL_POINTS.index("os.replace@12")
    assert which == {"modal": "new" if swapped else "old", "report": "new" if swapped else "old"}


def test_a_run_after_a_kill_cleans_up_and_succeeds(tmp_path, versions):
    out = _fresh_old(versions, tmp_path)
    assert _drive(out, NEW, kill="os.fsync@35").returncode == -signal.SIGKILL
    assert any(p.name.endswith(".tmp") for p in out.iterdir())  # the killed run's half generation
    assert _drive(out, NEW).returncode == 0
    assert _assert_whole(out, versions) == {"modal": "new", "report": "new"}
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]
    assert len([p for p in out.iterdir() if p.name.startswith(".current.g")]) <= 2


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
    assert _assert_whole(out, versions) == {"modal": "old", "report": "old"}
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
    assert _assert_whole(out, versions) == {"modal": "old", "report": "old"}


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
    procs = [popen("pipeline", ["--out", out, *NEW]) for _ in range(2)]
    results = [(p.wait(120), p.stderr.read()) for p in procs]
    codes = sorted(c for c, _ in results)
    assert codes in ([0, 0], [0, 2]), results
    for code, err in results:
        if code == 2:
            assert "is in use by pid" in _one_line(err)
    assert _assert_whole(out, versions) == {"modal": "new", "report": "new"}


@pytest.mark.parametrize("entry", ["modal", "report", "export"])
def test_a_users_file_in_out_is_refused_and_kept(tmp_path, capsys, entry):
    """Item 1: a regular file of the user's named modal/report/export was replaced by the link."""
    (tmp_path / entry).write_text("my notes\n")
    assert pipeline.main(["--out", str(tmp_path), *NEW]) == 2
    line = _one_line(capsys.readouterr().err)
    assert f"{tmp_path / entry}: is a file that this run did not write" in line
    assert (tmp_path / entry).read_text() == "my notes\n"


def test_a_planted_lock_link_is_refused_and_the_victim_kept(tmp_path, capsys):
    """Item 2: OUT/.lock -> victim.txt was followed and the victim overwritten with the pid line."""
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / ".lock").symlink_to(victim)
    assert pipeline.main(["--out", str(out), *NEW]) == 2
    assert ".lock: is not a regular file" in _one_line(capsys.readouterr().err)
    assert victim.read_text() == "precious\n"


def test_an_out_inside_a_generation_is_refused(tmp_path, capsys):
    """Item 1: an --out inside an older run's generation was lost at that run's next clean-up."""
    from brm_kernel.atomic import output_set
    with output_set(tmp_path, entries=("modal",)) as g:
        (g / "modal").mkdir()
    assert pipeline.main(["--out", str(tmp_path / "modal" / "nested"), *NEW]) == 2
    assert "lies inside" in _one_line(capsys.readouterr().err)


def test_a_too_long_out_is_one_line(tmp_path, capsys):
    """An --out component over 255 bytes (ENAMETOOLONG) was a traceback: now exit 74, one line."""
    out = tmp_path / ("x" * 300)
    assert pipeline.main(["--out", str(out), *NEW]) == 74
    assert "File name too long (ENAMETOOLONG)" in _one_line(capsys.readouterr().err)
