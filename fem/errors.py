"""Project exceptions for the FE stage.

Every bad input raises :class:`FEInputError` (a ``ValueError``) whose message names the
parameter, the value received and the allowed range, so a user can fix it without reading code.
"""

import numpy as np


class FEInputError(ValueError):
    """Invalid input to the FE stage: the message names parameter, value and allowed range."""


def require(ok: bool, name: str, value, allowed: str) -> None:
    """Raise :class:`FEInputError` unless ``ok``; ``allowed`` describes the valid range in words."""
    if not ok:
        raise FEInputError(f"{name} = {value!r} is not allowed; allowed range: {allowed}")


def require_count(name: str, value, minimum: int) -> int:
    """``value`` as an int if it is an integer (not a bool) ≥ ``minimum``; else FEInputError."""
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= minimum
    require(ok, name, value, f"an integer >= {minimum}")
    return int(value)
