"""The dynamics package's errors, in the project's vocabulary (``brm_kernel.errors``): every bad
input raises a :class:`BrmDynError` (an ``InputError``, a ``ValueError``) naming its key or
parameter, the value and the allowed range; a failed integration of accepted input raises
:class:`IntegrationError`, a wall-clock limit :class:`SimulationTimeout` (both
``ComputationError``, a ``RuntimeError``)."""

from brm_kernel.errors import ComputationError, InputError, check  # check: raise a BrmDynError unless ok


class BrmDynError(InputError):
    """Base class of the brm_dyn input errors."""


class LayoutError(BrmDynError):
    """A layout (TOML or object) is malformed or does not put B* at the origin."""


class InertiaError(BrmDynError):
    """A rigid mass matrix M_AR is not a physical 6 × 6 rigid-body mass."""


class FreeFreeInputError(BrmDynError):
    """The Eq 24 matrices or the angle grid have the wrong shape or structure."""


class ControlInputError(BrmDynError):
    """A gain, time constant or filter parameter is outside its allowed range."""


class SimulationInputError(BrmDynError):
    """A plant, command, initial state or solver setting is outside its allowed range."""


class IntegrationError(ComputationError):
    """The ODE integration (scipy's solve_ivp) failed on an accepted plant and command."""


class SimulationTimeout(ComputationError, TimeoutError):
    """A simulation reached its wall-clock limit (brm_dyn.simulation.engagement.StopRule); not bad input."""


__all__ = ["BrmDynError", "ControlInputError", "FreeFreeInputError", "InertiaError", "IntegrationError",
           "LayoutError", "SimulationInputError", "SimulationTimeout", "check"]
