"""Exceptions of the dynamics package: every bad input names its key or parameter, the value
and the allowed range (STYLE: project exceptions subclass ``ValueError``)."""


class BrmDynError(ValueError):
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


def check(ok: bool, error: type, name: str, value, allowed: str) -> None:
    """Raise ``error`` naming ``name``, ``value`` and the ``allowed`` range unless ``ok``."""
    if not ok:
        raise error(f"{name} = {value!r} is invalid; allowed: {allowed}")


class SimulationTimeout(TimeoutError):
    """A simulation reached its wall-clock limit (brm_dyn.simulation.StopRule); not bad input."""
