"""Atomic replacement of files and directories, and the exclusive lock of an output directory
(every writer of modal_data and the main job use them).

- :func:`staged_files`: a group of files in one directory. Each is staged as a fsynced
  temporary ``.<final>.<random>.tmp`` beside its final name; when the group is complete the
  temporaries are moved into place with ``os.replace`` in staging order (so the file that names
  the others can go last) and the directory is fsynced. If anything fails first, the
  temporaries are removed and the old files stay as they were. Each file is replaced whole,
  the group file by file: a crash between two renames leaves a mix that the reader refuses
  (the JSON names the others with their checksums). :func:`replace_file` is its one-file form.
- :func:`output_set`: an output directory's set of outputs (the main job's modal/, report/ and
  export/; a CLI's files) replaced by **one** rename. ``<out>/<name>`` (``current`` for the
  main job) is a symbolic link to a generation directory ``<out>/.<name>.g<token>`` and each
  output ``<out>/<entry>`` a link ``<name>/<entry>`` through it, so a reader sees the old run
  or the new run, never a mix. The new generation is written as ``.<name>.g<token>.tmp``,
  fsynced, renamed, and the link is swapped with one ``os.replace``. Each generation holds a
  marker (``.brm-generation``) naming it: clean-up deletes only such directories (the killed
  runs' stages, generations older than the previous one), never a file of the user's. A file
  or directory of the user's where an output link goes, or an output directory inside a
  generation, is refused as bad input before any work.
- :func:`exclusive_lock`: ``fcntl.flock`` on the output directory itself and on
  ``<directory>/.lock`` (opened without following links, a regular file of ours with one
  name); a second holder is refused at once with :class:`OutputInUseError` naming the holder
  (pid, start time); a dead holder's lock that its leftover processes still hold is taken
  over with a message. :func:`worker_init` makes a forked worker drop the lock and die with
  its parent.

Modes: a staged file gets the mode an ordinary ``open(path, "w")`` gives, ``0o666`` less the
caller's umask (not ``mkstemp``'s private ``0o600``), set on the temporary before the rename; a
generation directory gets ``0o777`` less the umask, as ``mkdir`` gives.

Write failures (``OSError``) leave through here with the path they concern, so an error line
can name it.
"""

import errno
import fcntl
import os
import re
import shutil
import stat
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

from brm_kernel.errors import OutputInUseError, UnsafeOutputError

LOCK_NAME = ".lock"
GENERATION_MARKER = ".brm-generation"  # inside each generation, naming it: what clean-up may delete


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


def _remove(path: Path) -> None:
    shutil.rmtree(path, ignore_errors=True)


def _notify(message: str) -> None:
    print(message, file=sys.stderr)


def _fsync_tree(root: Path) -> None:
    for d, _, files in os.walk(root):
        for f in files:
            _fsync(Path(d) / f)
        _fsync_dir(Path(d))


def _generation_prefix(name: str) -> str:
    return f".{name.lstrip('.')}.g"


def _is_ours(path: Path, prefix: str) -> bool:
    """Whether ``path`` is a generation (or a killed run's stage) this module made: a real
    directory named ``<prefix>…`` holding a marker that names it."""
    if not path.name.startswith(prefix) or path.is_symlink() or not path.is_dir():
        return False
    try:
        token = (path / GENERATION_MARKER).read_text()
    except (OSError, UnicodeDecodeError):
        return False
    return token.strip() in (path.name, path.name.removesuffix(".tmp"))


def _refuse_inside_generation(out: Path) -> None:
    """An output directory inside a generation (``--out out/current/…``) is deleted with that
    generation by a later run of the outer directory: refused."""
    for d in (out.resolve(), *out.resolve().parents):
        if (d / GENERATION_MARKER).is_file():
            raise UnsafeOutputError(out, f"lies inside {d}, an output generation that a later run deletes; "
                                         "allowed: a directory outside every output generation")


def _refuse_foreign(out: Path, entry: str, name: str) -> None:
    """``out/entry`` is where a link into the output set goes: refused if it is anything but
    absent or a symbolic link (a link holds no data; a file or directory of the user's does)."""
    path = out / entry
    if path.is_symlink() or not os.path.lexists(path):
        return
    kind = "a directory" if path.is_dir() else "a file"
    raise UnsafeOutputError(path, f"is {kind} that this run did not write; it is never replaced or deleted: move it "
                                  f"away or choose another output directory (the outputs are links into {out / name})")


def _link(out: Path, entry: str, target: str) -> None:
    """``out/entry`` becomes a symbolic link to ``target`` by one rename (a no-op if it is one)."""
    path = out / entry
    if path.is_symlink() and os.readlink(path) == target:
        return
    tmp = out / f".{entry}.link{os.getpid()}.tmp"
    tmp.unlink(missing_ok=True)
    os.symlink(target, tmp)  # relative: the output directory can be moved whole
    os.replace(tmp, path)


@contextmanager
def output_set(out, name: str = "current", entries=()):
    """Yield a new, empty generation directory to fill with the output set ``name`` of the
    output directory ``out`` (module doc); on leaving the block without error it becomes the
    set in one swap of the link ``out/name``, and each top-level entry ``e`` of it is reached
    as ``out/e`` → ``name/e``. On an error nothing visible changes and the partial generation
    is removed. ``entries``: the top-level names the set will hold, checked before any work
    (every name is checked again before the swap). Callers hold :func:`exclusive_lock` on
    ``out``, so a stage found at the start is a killed run's and is removed.

    Raises :class:`UnsafeOutputError` (bad input) where ``out`` lies inside a generation or an
    entry's place holds a file or directory that is not a link (the user's: never deleted)."""
    out = Path(out)
    link, prefix = out / name, _generation_prefix(name)
    _refuse_inside_generation(out)
    for entry in (name, *entries):
        _refuse_foreign(out, entry, name)
    previous = out / os.readlink(link) if link.is_symlink() else None
    for p in out.glob(".*.link*.tmp"):  # a killed run's half-made links (a link holds no data)
        if p.is_symlink() and os.readlink(p).startswith((f"{name}/", prefix)):
            p.unlink()
    for p in out.glob(f"{prefix}*"):
        if p != previous and _is_ours(p, prefix):
            _remove(p)
        elif p.name.endswith(".tmp") and p.is_dir() and not p.is_symlink():
            try:
                p.rmdir()  # a stage killed before its marker: empty, so rmdir can lose nothing
            except OSError:
                pass
    token = f"{prefix}{time.time_ns():x}{os.getpid():x}"
    stage = out / f"{token}.tmp"
    try:
        stage.mkdir()
        (stage / GENERATION_MARKER).write_text(token + "\n")
    except OSError as e:
        _remove(stage)
        raise _named(e, stage) from e
    try:
        yield stage
        new = sorted(p.name for p in stage.iterdir() if p.name != GENERATION_MARKER)
        for entry in new:
            _refuse_foreign(out, entry, name)
        _fsync_tree(stage)
        final = out / token
        os.rename(stage, final)
        _link(out, name, final.name)
        for entry in new:
            _link(out, entry, f"{name}/{entry}")
        for p in out.iterdir():  # links to entries the new set no longer holds
            if p.is_symlink() and os.readlink(p) == f"{name}/{p.name}" and p.name not in new:
                p.unlink()
        _fsync_dir(out)
    except BaseException as e:
        _remove(stage)
        if isinstance(e, OSError):
            raise _named(e, stage) from e
        raise
    for p in out.glob(f"{prefix}*"):  # keep the new and the previous generation
        if p not in (final, previous) and _is_ours(p, prefix):
            _remove(p)


# Descriptors of the output locks this process holds: a forked worker closes its copies
# (worker_init), so that only the run itself holds them and they end with it.
_HELD: set[int] = set()


def _open_lock_file(lock: Path) -> int:
    """The descriptor of the lock file ``lock``, created if missing, never through a link: a
    lock that is not a regular file of ours with one name is refused, so writing the holder
    line can change no other file."""
    try:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC, 0o644)
    except OSError as e:
        if e.errno in (errno.ELOOP, errno.EISDIR, errno.ENXIO):
            raise UnsafeOutputError(lock, "is not a regular file (a symbolic link, directory or device); a lock is "
                                          "never written through it: remove it") from None
        raise _named(e, lock) from e
    st = os.fstat(fd)
    reason = ("is not a regular file" if not stat.S_ISREG(st.st_mode) else
              f"belongs to uid {st.st_uid}, not to this user" if st.st_uid != os.geteuid() else
              f"has {st.st_nlink} names (a hard link to another file)" if st.st_nlink != 1 else None)
    if reason is not None:
        os.close(fd)
        raise UnsafeOutputError(lock, f"{reason}; a lock is never written through it: remove it")
    return fd


def _flocked(fd: int) -> bool:
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True


def _take_over(directory: Path) -> int:
    """A fresh ``.lock``, flocked, in place of one whose dead holder's leftover processes
    still hold it (they hold the old file, not the new); serialized by ``.lock.takeover`` so
    that two runs cannot both take over."""
    mutex = _open_lock_file(directory / f"{LOCK_NAME}.takeover")
    try:
        if not _flocked(mutex):
            raise OutputInUseError(str(directory), "a run taking over its lock")
        fd = _open_lock_file(directory / LOCK_NAME)  # another run may have taken over meanwhile
        holder, pid = _holder(fd)
        if pid is None or _alive(pid):
            os.close(fd)
            raise OutputInUseError(str(directory), holder)
        if _flocked(fd):
            return fd
        os.close(fd)
        fresh = directory / f"{LOCK_NAME}.new"
        fd = _open_lock_file(fresh)
        if not _flocked(fd):
            os.close(fd)
            raise OutputInUseError(str(directory), "a run taking over its lock")
        os.replace(fresh, directory / LOCK_NAME)
        return fd
    finally:
        os.close(mutex)


def _holder(fd: int) -> tuple[str, int | None]:
    """(the holder line of a lock file, its pid or None)."""
    line = os.pread(fd, 200, 0).decode("utf-8", "replace").strip() or "another process"
    match = re.match(r"pid (\d+) ", line)
    return line, int(match.group(1)) if match else None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextmanager
def exclusive_lock(directory, notify=_notify):
    """Hold the exclusive lock of the output directory ``directory`` for the block: a
    ``flock`` on the directory itself (deleting ``.lock`` cannot free it) and one on the file
    ``directory/.lock``, which holds the holder's line (pid, start time). Raise
    :class:`OutputInUseError` at once, naming the holder, if a live process holds it; a lock
    whose named holder is dead but whose flock lives on in processes it left is taken over
    with a message through ``notify``. A ``.lock`` that is not a regular file of ours raises
    :class:`UnsafeOutputError`."""
    directory = Path(directory)
    try:
        dir_fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    except OSError as e:
        raise _named(e, directory) from e
    fds = [dir_fd]
    try:
        fds.append(lock_fd := _open_lock_file(directory / LOCK_NAME))
        if not (_flocked(dir_fd) and _flocked(lock_fd)):
            holder, pid = _holder(lock_fd)
            if pid is None or _alive(pid):
                raise OutputInUseError(str(directory), holder)
            fds.append(lock_fd := _take_over(directory))
            notify(f"{directory}: taking over the lock of {holder}, which is no longer running (processes it "
                   "left still held it)")
        os.ftruncate(lock_fd, 0)
        stamp = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        os.pwrite(lock_fd, f"pid {os.getpid()} started {stamp}\n".encode(), 0)
        _HELD.update(fds)
        yield directory / LOCK_NAME
    finally:
        for fd in fds:
            _HELD.discard(fd)
            os.close(fd)


def worker_init() -> None:
    """Initializer of a worker process forked by a run (``ProcessPoolExecutor(initializer=…)``):
    close the run's inherited lock descriptors (the lock ends with the run, not with its
    workers) and have the kernel kill the worker when its parent dies
    (brm_kernel.process.die_with_parent)."""
    from brm_kernel.process import die_with_parent

    parent = os.getppid()
    for fd in list(_HELD):
        try:
            os.close(fd)
        except OSError:
            pass
    _HELD.clear()
    die_with_parent()
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)
