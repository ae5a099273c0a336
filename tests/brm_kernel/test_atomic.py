"""brm_kernel.atomic: a directory replaced in one step (old whole or new whole, leftovers
cleaned), files replaced whole, and the exclusive lock that names its holder."""

import os

import pytest

from brm_kernel.atomic import LOCK_NAME, exclusive_lock, replaced_directory, staged_files
from brm_kernel.errors import OutputInUseError


def _fill(d, tag, n=3):
    for k in range(n):
        (d / f"f{k}.txt").write_text(f"{tag} {k}\n")


def _content(path):
    return {p.name: p.read_text() for p in sorted(path.iterdir())}


def test_directory_replaced_whole(tmp_path):
    target = tmp_path / "report"
    with replaced_directory(target) as d:
        _fill(d, "old")
    with replaced_directory(target) as d:
        _fill(d, "new", 2)
    assert target.is_symlink() and _content(target) == {"f0.txt": "new 0\n", "f1.txt": "new 1\n"}
    gens = [p for p in tmp_path.iterdir() if p.name.startswith(".report.")]
    assert len(gens) == 2  # the new and the previous generation, nothing else


@pytest.mark.parametrize("fail_after", [0, 1, 3])
def test_failure_inside_leaves_the_old_directory(tmp_path, fail_after):
    target = tmp_path / "modal"
    with replaced_directory(target) as d:
        _fill(d, "old")
    with pytest.raises(RuntimeError, match="boom"):
        with replaced_directory(target) as d:
            _fill(d, "new", fail_after)
            raise RuntimeError("boom")
    assert _content(target) == {f"f{k}.txt": f"old {k}\n" for k in range(3)}
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


def test_leftovers_of_a_killed_run_are_removed(tmp_path):
    target = tmp_path / "modal"
    with replaced_directory(target) as d:
        _fill(d, "old")
    (tmp_path / ".modal.gdead.x.tmp").mkdir()  # a killed run's half generation
    (tmp_path / ".modal.link1.tmp").symlink_to("nowhere")
    with replaced_directory(target) as d:
        _fill(d, "new")
    names = sorted(p.name for p in tmp_path.iterdir())
    assert ".modal.gdead.x.tmp" not in names and ".modal.link1.tmp" not in names


def test_a_plain_directory_is_taken_over(tmp_path):
    target = tmp_path / "modal"
    target.mkdir()
    _fill(target, "legacy")
    with replaced_directory(target) as d:
        _fill(d, "new")
    assert target.is_symlink() and _content(target)["f0.txt"] == "new 0\n"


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
