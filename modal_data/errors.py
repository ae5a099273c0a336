"""Project exceptions for the modal file format.

:class:`ModalDataError` (a ``ValueError``) is raised for every bad modal set, on disk or in
memory. Its message names the file (when there is one), the key and the reason, so a user can
find the fault without reading code; the three parts are also kept as attributes.
"""


class ModalDataError(ValueError):
    """A modal set that cannot be written or read: ``file`` (or None), ``key``, ``reason``."""

    def __init__(self, key: str, reason: str, file=None):
        self.file = None if file is None else str(file)
        self.key = key
        self.reason = reason
        where = f"{self.file}: " if self.file is not None else ""
        super().__init__(f"{where}{key}: {reason}")


def require(ok: bool, name: str, value, allowed: str) -> None:
    """Raise :class:`ModalDataError` unless ``ok``; ``allowed`` describes the valid range in words."""
    if not ok:
        raise ModalDataError(name, f"value {value!r} is not allowed; allowed range: {allowed}")


class OutputInUseError(ValueError):
    """An output directory is locked by another run: ``directory`` and the ``holder`` line."""

    def __init__(self, directory: str, holder: str):
        self.directory, self.holder = directory, holder
        super().__init__(f"{directory} is in use by {holder}; wait for that run to end or choose another "
                         "output directory")
