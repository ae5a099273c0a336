"""Atomic replacement of files and directories, and the exclusive lock of an output directory
(every writer of modal_data and the main job use them).

- :func:`staged_files`: a group of files in one directory. Each is staged as a fsynced
  temporary ``.<final>.<random>.tmp`` beside its final name; when the group is complete the
  temporaries are moved into place with ``os.replace`` in staging order (so the file that names
  the others can go last) and the directory is fsynced. If anything fails first, the
  temporaries are removed and the old files stay as they were. Each file is replaced whole,
  the group file by file: a crash between two renames leaves a mix that the reader refuses
  (the JSON names the others with their checksums). :func:`replace_file` is its one-file form.
- :func:`replaced_directory`: a whole directory (a modal set with its arrays and exports, the
  report) replaced by **one** rename. ``<parent>/<name>`` is a symbolic link to a generation
  directory ``<parent>/.<name>.<token>``; the new generation is written in
  ``.<name>.<token>.tmp``, fsynced, renamed, and the link is swapped with one ``os.replace``,
  so a reader that resolves ``<name>`` once sees the old whole or the new whole. Leftovers of
  killed runs (``*.tmp``, generations the link no longer names) are removed by the next
  replacement, which keeps the previous generation for readers still inside it.
- :func:`exclusive_lock`: ``fcntl.flock`` on ``<directory>/.lock``; a second holder is refused
  at once with :class:`OutputInUseError` naming the holder (pid, start time).

Modes: a staged file gets the mode an ordinary ``open(path, "w")`` gives, ``0o666`` less the
caller's umask (not ``mkstemp``'s private ``0o600``), set on the temporary before the rename; a
generation directory gets ``0o777`` less the umask, as ``mkdir`` gives.

Write failures (``OSError``) leave through here with the path they concern, so an error line
can name it.
"""

import fcntl
import os
import shutil
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

from brm_kernel.errors import OutputInUseError

LOCK_NAME = ".lock"


def _fsync(path: Path) -> None:
    with open(path, "rb+") as f:
        os.fsync(f.fileno())


def _fsync_dir(directory: Path) -> None:
    dir_fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)


def current_umask() -> int:
    """The process's umask, read without changing it where Linux shows it (``Umask:`` in
    ``/proc/self/status``, kernel >= 4.7). Elsewhere it is read by ``os.umask(0o077)`` and set
    back at once: another thread creating a file inside that instant gets the most private
    mode, never a more open one (``os.umask`` is process-wide; no read-only call exists)."""
    try:
        with open("/proc/self/status", "rb") as f:
            for line in f:
                if line.startswith(b"Umask:"):
                    return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o077)
    os.umask(mask)
    return mask


def _named(error: OSError, path) -> OSError:
    """``error`` with ``path`` as its filename when it has none (a failed write names no file)."""
    if error.filename is None and error.errno is not None:
        return type(error)(error.errno, error.strerror, str(path))
    return error


@contextmanager
def staged_files(directory):
    """Yield ``stage(final, data=None, writer=None) -> bytes``: write ``data`` (or call
    ``writer(tmp_path)``) to a fsynced temporary for ``directory / final``, returning its bytes.
    On leaving the block without error the staged files replace their finals, in order."""
    directory = Path(directory)
    temps: dict[str, Path] = {}
    mode = 0o666 & ~current_umask()

    def stage(final: str, data: bytes | None = None, writer=None) -> bytes:
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{final}.", suffix=".tmp")
        os.close(fd)
        temps[final] = Path(tmp)
        try:
            if writer is None:
                temps[final].write_bytes(data)
            else:
                writer(temps[final])
                data = temps[final].read_bytes()
            temps[final].chmod(mode)  # a writer may have recreated it: set after it, before the rename
            _fsync(temps[final])
        except OSError as e:
            raise _named(e, directory / final) from e
        return data

    try:
        yield stage
        for final in list(temps):  # insertion order
            os.replace(temps[final], directory / final)
            del temps[final]
    finally:
        for tmp in temps.values():
            tmp.unlink(missing_ok=True)
    _fsync_dir(directory)


def replace_file(path, data: bytes | None = None, writer=None) -> Path:
    """Replace the one file ``path`` whole (``data``, or ``writer(tmp_path)``, as
    :func:`staged_files`); returns its absolute path."""
    path = Path(path).absolute()
    with staged_files(path.parent) as stage:
        stage(path.name, data, writer)
    return path


def _generations(parent: Path, name: str):
    return [p for p in parent.iterdir() if p.name.startswith(f".{name}.") and p.is_dir() and not p.is_symlink()]


def _remove(path: Path) -> None:
    shutil.rmtree(path, ignore_errors=True)


@contextmanager
def replaced_directory(path):
    """Yield a new, empty directory to fill; on leaving the block without error it becomes
    ``path`` in one atomic step (module doc). On an error the old ``path`` stays as it was and
    the partial generation is removed. ``path``'s parent must exist; callers serialize writers
    of one ``path`` (:func:`exclusive_lock`) — leftovers found at the start are removed.

    A ``path`` that is a plain directory (written before generations existed) is moved aside
    into a generation first: the only step at which a crash leaves no ``path`` (the old
    content is then in ``.<name>.legacy…``)."""
    path = Path(path)
    parent, name = path.parent, path.name
    previous = parent / os.readlink(path) if path.is_symlink() else None
    for p in parent.glob(f".{name}.link*.tmp"):  # a killed run's half-made link
        p.unlink(missing_ok=True)
    for p in _generations(parent, name):
        if p.name.endswith(".tmp") or (previous is not None and p != previous):
            _remove(p)
    try:
        stage = Path(tempfile.mkdtemp(dir=parent, prefix=f".{name}.g{time.time_ns():x}.", suffix=".tmp"))
        stage.chmod(0o777 & ~current_umask())  # as mkdir gives, not mkdtemp's private 0o700
    except OSError as e:
        raise _named(e, parent) from e
    try:
        yield stage
        for root, _, files in os.walk(stage):
            for f in files:
                _fsync(Path(root) / f)
            _fsync_dir(Path(root))
        final = stage.with_name(stage.name[:-len(".tmp")])
        os.rename(stage, final)
        link = parent / f".{name}.link{os.getpid()}.tmp"
        os.symlink(final.name, link)  # relative: the output directory can be moved whole
        if path.is_dir() and not path.is_symlink():
            os.rename(path, parent / f".{name}.legacy{time.time_ns():x}")
        os.replace(link, path)
        _fsync_dir(parent)
    except BaseException as e:
        _remove(stage)
        if isinstance(e, OSError):
            raise _named(e, stage) from e
        raise
    for p in _generations(parent, name):  # keep the new and the previous generation
        if p != final and p != previous:
            _remove(p)


@contextmanager
def exclusive_lock(directory):
    """Hold an exclusive ``flock`` on ``directory/.lock`` for the block; raise
    :class:`OutputInUseError` at once, naming the holder's pid and start time, if another
    process holds it. The lock file keeps the last holder's line; only the flock counts."""
    lock = Path(directory) / LOCK_NAME
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError as e:
        raise _named(e, lock) from e
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode("utf-8", "replace").strip() or "another process"
            raise OutputInUseError(str(directory), holder) from None
        os.ftruncate(fd, 0)
        stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        os.pwrite(fd, f"pid {os.getpid()} started {stamp}\n".encode(), 0)
        yield lock
    finally:
        os.close(fd)
