"""Project exceptions for the FE stage.

Every bad input raises :class:`FEInputError` (a ``ValueError``) whose message names the
parameter, the value received and the allowed range, so a user can fix it without reading code.
"""


class FEInputError(ValueError):
    """Invalid input to the FE stage: the message names parameter, value and allowed range."""


def require(ok: bool, name: str, value, allowed: str) -> None:
    """Raise :class:`FEInputError` unless ``ok``; ``allowed`` describes the valid range in words."""
    if not ok:
        raise FEInputError(f"{name} = {value!r} is not allowed; allowed range: {allowed}")
