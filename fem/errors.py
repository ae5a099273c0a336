"""The FE stage's errors, in the project's vocabulary (``brm_kernel.errors``).

Every bad input raises :class:`FEInputError` (an ``InputError``, a ``ValueError``) whose message
names the parameter, the value received and the allowed range, so a user can fix it without
reading code. A failing computation on accepted input raises :class:`SolverError` (a
factorization or eigen-solve) or :class:`CalculiXError` (the external ``ccx``), both
``ComputationError`` (a ``RuntimeError``).
"""

import numpy as np

from brm_kernel.errors import ComputationError, InputError


class FEInputError(InputError):
    """Invalid input to the FE stage: the message names parameter, value and allowed range."""


class SolverError(ComputationError):
    """A factorization or eigen-solve failed on an accepted model (e.g. PARDISO's error code)."""


class CalculiXError(ComputationError):
    """CalculiX's ``ccx`` failed or ran out of time on a deck we wrote."""


require = FEInputError.require  # raise FEInputError naming name, value and the allowed range unless ok


def require_count(name: str, value, minimum: int) -> int:
    """``value`` as an int if it is an integer (not a bool) ≥ ``minimum``; else FEInputError."""
    ok = isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= minimum
    require(ok, name, value, f"an integer >= {minimum}")
    return int(value)
