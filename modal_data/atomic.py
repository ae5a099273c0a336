"""Atomic replacement of a group of files in one directory (every writer of modal_data uses it).

Each file is staged as a fsynced temporary file ``.<final>.<random>.tmp`` beside its final
name; when the group is complete the temporaries are moved into place with ``os.replace`` in
staging order (so the file that names the others can go last) and the directory is fsynced,
making the renames durable. If anything fails first, the temporaries are removed and the old
files stay as they were.
"""

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path


def _fsync(path: Path) -> None:
    with open(path, "rb+") as f:
        os.fsync(f.fileno())


@contextmanager
def staged_files(directory):
    """Yield ``stage(final, data=None, writer=None) -> bytes``: write ``data`` (or call
    ``writer(tmp_path)``) to a fsynced temporary for ``directory / final``, returning its bytes.
    On leaving the block without error the staged files replace their finals, in order."""
    directory = Path(directory)
    temps: dict[str, Path] = {}

    def stage(final: str, data: bytes | None = None, writer=None) -> bytes:
        fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{final}.", suffix=".tmp")
        os.close(fd)
        temps[final] = Path(tmp)
        if writer is None:
            temps[final].write_bytes(data)
        else:
            writer(temps[final])
            data = temps[final].read_bytes()
        _fsync(temps[final])
        return data

    try:
        yield stage
        for final in list(temps):  # insertion order
            os.replace(temps[final], directory / final)
            del temps[final]
    finally:
        for tmp in temps.values():
            tmp.unlink(missing_ok=True)
    dir_fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(dir_fd)
    finally:
        os.close(dir_fd)
