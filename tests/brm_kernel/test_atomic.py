"""brm_kernel.atomic: an output set replaced in one step (old whole or new whole, leftovers
cleaned, only what the project made and marked deleted, never a file of the user's), files
replaced whole, and the exclusive lock (names its holder, never written through a link,
survives the deletion of .lock, taken over from a dead holder, dropped by forked workers)."""

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from brm_kernel.atomic import GENERATION_MARKER, LOCK_NAME, exclusive_lock, output_set, staged_files
from brm_kernel.errors import OutputInUseError, UnsafeOutputError
from tests.fault_injection import REPO


def _fill(d, tag, n=3):
    for k in range(n):
        (d / f"f{k}.txt").write_text(f"{tag} {k}\n")


def _content(path):
    return {p.name: p.read_text() for p in sorted(path.iterdir())}


def _write(out, tag, parts=("modal", "report")):
    with output_set(out, entries=parts) as g:
        for part in parts:
            (g / part).mkdir()
            _fill(g / part, f"{tag} {part}")


def _generations(out):
    return sorted(p.name for p in out.iterdir() if p.name.startswith(".current.g"))


def test_output_set_replaced_whole(tmp_path):
    _write(tmp_path, "old")
    _write(tmp_path, "new")
    for part in ("modal", "report"):
        assert (tmp_path / part).is_symlink() and os.readlink(tmp_path / part) == f"current/{part}"
        assert _content(tmp_path / part)["f0.txt"] == f"new {part} 0\n"
    assert len(_generations(tmp_path)) == 2  # the new and the previous generation, nothing else
    assert all((tmp_path / g / GENERATION_MARKER).read_text().strip() == g for g in _generations(tmp_path))


def test_an_entry_the_new_set_lacks_is_unlinked(tmp_path):
    _write(tmp_path, "old", ("modal", "report", "export"))
    _write(tmp_path, "new", ("modal", "report"))
    assert not os.path.lexists(tmp_path / "export")  # not the old run's export beside the new run


@pytest.mark.parametrize("fail_after", [0, 1, 3])
def test_failure_inside_leaves_the_old_set(tmp_path, fail_after):
    _write(tmp_path, "old")
    with pytest.raises(RuntimeError, match="boom"):
        with output_set(tmp_path) as g:
            (g / "modal").mkdir()
            _fill(g / "modal", "new", fail_after)
            raise RuntimeError("boom")
    assert _content(tmp_path / "modal")["f0.txt"] == "old modal 0\n"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_leftovers_of_a_killed_run_are_removed(tmp_path):
    _write(tmp_path, "old")
    killed = tmp_path / ".current.gdead.tmp"  # a killed run's stage, marked as ours
    killed.mkdir()
    (killed / GENERATION_MARKER).write_text(".current.gdead\n")
    (tmp_path / ".current.gempty.tmp").mkdir()  # killed before its marker: empty
    (tmp_path / ".modal.link1.tmp").symlink_to("current/modal")
    _write(tmp_path, "new")
    names = sorted(p.name for p in tmp_path.iterdir())
    assert not [n for n in names if n.endswith(".tmp")], names


def test_clean_up_deletes_only_what_it_marked(tmp_path):
    """Item 1: a user's backup beside the generations (by `cp -r`, marker and all, or any name
    like ours) survives every clean-up; so does an unmarked directory named like a generation."""
    _write(tmp_path, "old")
    gen = tmp_path / os.readlink(tmp_path / "current")
    keep = [tmp_path / ".modal.bak", tmp_path / f"{gen.name}.bak", tmp_path / ".current.gffff"]
    for k in keep:
        subprocess.run(["cp", "-r", str(gen if k.name != ".current.gffff" else tmp_path / "current/modal"), str(k)],
                       check=True)
    for _ in range(3):
        _write(tmp_path, "new")
    assert all(k.is_dir() and any(k.iterdir()) for k in keep)


@pytest.mark.parametrize("kind", ["file", "directory"])
@pytest.mark.parametrize("entry", ["modal", "report", "current"])
def test_a_users_file_where_an_output_goes_is_refused_not_deleted(tmp_path, kind, entry):
    path = tmp_path / entry
    if kind == "file":
        path.write_text("mine\n")
    else:
        path.mkdir()
        (path / "mine.txt").write_text("mine\n")
    with pytest.raises(UnsafeOutputError, match=f"{entry}: is a {kind} that this run did not write"):
        _write(tmp_path, "new")
    assert (path.read_text() if kind == "file" else (path / "mine.txt").read_text()) == "mine\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [entry]  # nothing else written


def test_a_users_file_found_at_the_swap_is_refused_not_deleted(tmp_path):
    """An entry not announced before the work is checked again before the swap."""
    (tmp_path / "extra.csv").write_text("mine\n")
    with pytest.raises(UnsafeOutputError, match="extra.csv"):
        with output_set(tmp_path) as g:
            (g / "extra.csv").write_text("ours\n")
    assert (tmp_path / "extra.csv").read_text() == "mine\n" and not os.path.lexists(tmp_path / "current")


def test_an_output_inside_a_generation_is_refused(tmp_path):
    """Item 1: --out inside an older run's generation would be deleted by its next clean-up."""
    _write(tmp_path, "old")
    for inner in (tmp_path / "current" / "modal" / "nested", tmp_path / "current"):
        inner.mkdir(exist_ok=True)
        with pytest.raises(UnsafeOutputError, match="lies inside .*an output generation"):
            _write(inner, "nested")


def test_a_legacy_link_is_replaced_and_its_target_kept(tmp_path):
    """An earlier version's out/modal -> .modal.g… link becomes a link through current/; its
    directory (not marked, so not provably ours) stays."""
    legacy = tmp_path / ".modal.g1.x"
    legacy.mkdir()
    _fill(legacy, "legacy")
    (tmp_path / "modal").symlink_to(legacy.name)
    _write(tmp_path, "new")
    assert _content(tmp_path / "modal")["f0.txt"] == "new modal 0\n" and _content(legacy)["f0.txt"] == "legacy 0\n"


def test_staged_file_write_error_names_the_file(tmp_path, monkeypatch):
    def full(self, data):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(type(tmp_path), "write_bytes", full)
    with pytest.raises(OSError) as info:
        with staged_files(tmp_path) as stage:
            stage("a.json", b"{}")
    assert info.value.filename == str(tmp_path / "a.json")
    monkeypatch.undo()
    assert list(tmp_path.iterdir()) == []


def test_second_holder_is_refused_with_the_holder_named(tmp_path):
    with exclusive_lock(tmp_path):
        with pytest.raises(OutputInUseError) as info:
            with exclusive_lock(tmp_path):
                pass
    assert f"pid {os.getpid()} started" in str(info.value)
    with exclusive_lock(tmp_path):  # released: free again
        pass


# File modes: what an ordinary open() gives under the caller's umask (0o644 under 022, 0o600
# under 077), never mkstemp's private 0o600 regardless of the umask.

@pytest.fixture(params=[0o022, 0o077])
def umask(request):
    old = os.umask(request.param)
    yield request.param
    os.umask(old)


def _modes(root):
    """{relative path: permission bits} of every file and directory below ``root`` (links resolved)."""
    out = {}
    for dirpath, dirs, files in os.walk(root, followlinks=True):
        for name in dirs + files:
            p = os.path.join(dirpath, name)
            out[os.path.relpath(p, root)] = (os.path.isdir(p), os.stat(p).st_mode & 0o777)
    return out


def _assert_umask_modes(root, mask):
    modes = _modes(root)
    assert modes
    for rel, (is_dir, mode) in modes.items():
        if rel.endswith(LOCK_NAME):
            continue
        assert mode == (0o777 if is_dir else 0o666) & ~mask, (rel, oct(mode))


def test_current_umask_matches_os_umask(umask):
    from brm_kernel.atomic import current_umask
    assert current_umask() == umask and os.umask(umask) == umask  # read, and left unchanged


@pytest.mark.parametrize("plant", ["symlink", "hardlink", "fifo", "directory"])
def test_a_planted_lock_is_refused_and_never_written_through(tmp_path, plant):
    """Item 2: .lock → victim (a symlink or a second name) would be overwritten by the pid line."""
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    lock = tmp_path / ".lock"
    {"symlink": lambda: lock.symlink_to(victim), "hardlink": lambda: os.link(victim, lock),
     "fifo": lambda: os.mkfifo(lock), "directory": lock.mkdir}[plant]()
    with pytest.raises(UnsafeOutputError, match=r"\.lock: .*never written through it"):
        with exclusive_lock(tmp_path):
            pass
    assert victim.read_text() == "precious\n"


HOLDER = """
import os, sys, time
from brm_kernel.atomic import exclusive_lock, worker_init
with exclusive_lock(sys.argv[1]):
    if sys.argv[2] == "orphan":  # a child that outlives the holder, not cleaned by worker_init
        if (child := os.fork()) == 0:
            time.sleep(30); os._exit(0)
        print(child, flush=True)
    elif sys.argv[2] == "worker":  # a pool worker, forked with the project's initializer
        if os.fork() == 0:
            worker_init()
            print(os.getpid(), flush=True)
            time.sleep(30); os._exit(0)
        time.sleep(0.5)
    print("held", flush=True)
    time.sleep(30)
"""


def _holder(out, mode):
    p = subprocess.Popen([sys.executable, "-c", HOLDER, str(out), mode], stdout=subprocess.PIPE, text=True,
                         env={**os.environ, "PYTHONPATH": str(REPO)})
    lines = [p.stdout.readline().strip()]
    if mode in ("worker", "orphan"):
        lines.append(p.stdout.readline().strip())
    assert lines[-1] == "held"
    return p, lines


def _gone(pid, timeout=5.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        try:
            if os.waitpid(pid, os.WNOHANG)[0] == pid:
                return True
        except ChildProcessError:
            pass
        time.sleep(0.05)
    return False


def test_deleting_the_lock_file_does_not_free_the_lock(tmp_path):
    """Item 5: the lock is on the directory itself: a second run is refused after rm .lock."""
    p, _ = _holder(tmp_path, "plain")
    try:
        (tmp_path / ".lock").unlink()
        with pytest.raises(OutputInUseError):
            with exclusive_lock(tmp_path):
                pass
    finally:
        p.kill()
        p.wait()
    with exclusive_lock(tmp_path):  # the holder gone: free
        pass


def test_a_dead_holders_lock_is_taken_over_with_a_message(tmp_path):
    """Item 6: the holder killed, a child it left still holds the flock; the lock names a dead
    pid, so it is taken over (and a second taker is refused while the first holds it)."""
    p, (orphan, _) = _holder(tmp_path, "orphan")
    pid = p.pid
    p.kill()
    p.wait()
    messages = []
    try:
        with exclusive_lock(tmp_path, notify=messages.append):
            assert f"pid {os.getpid()} started" in (tmp_path / ".lock").read_text()
            with pytest.raises(OutputInUseError):
                with exclusive_lock(tmp_path, notify=messages.append):
                    pass
    finally:
        os.kill(int(orphan), signal.SIGKILL)
    assert len(messages) == 1 and f"taking over the lock of pid {pid} started" in messages[0]


def test_a_worker_dies_with_its_parent_and_does_not_hold_the_lock(tmp_path):
    """Item 6: a worker forked with worker_init neither holds the lock nor outlives the run."""
    p, (worker, _) = _holder(tmp_path, "worker")
    p.kill()
    p.wait()
    assert _gone(int(worker)), "the worker outlived its parent"
    messages = []
    with exclusive_lock(tmp_path, notify=messages.append):
        pass
    assert messages == []  # a plain free lock, no take-over
