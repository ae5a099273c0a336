"""The state vector y of the nonlinear simulation, slot by slot, by name.

Slots, in order: q (4, attitude of t, scalar last), omega (3, rad/s, t components), alpha (1,
rad), alpha_rate (1, rad/s), wheel (3, h_W N·m·s), q_c (4, commanded attitude), omega_c (3,
commanded rate), eta (n_τ + n_ρ modal coordinates, transmitter first), eta_rate (the same
rates), then the states of the continuous controller block (brm_dyn.control.laws.ControlBlock).

``RIGID_SLOTS`` is the one home of the rigid part: the integer offsets ``Q`` … ``OMEGA_C`` (the
first index of each slot) and ``N_RIGID`` are derived from it, and the compiled right-hand side
(brm_dyn.simulation.dynamics) reads y through them (numba folds module-level integers).
"""

from dataclasses import dataclass

import numpy as np

from brm_dyn.errors import SimulationInputError, check
from brm_dyn.simulation.quaternion import rotation_quaternion
from brm_dyn.simulation.scenario import InitialState

RIGID_SLOTS = (("q", 4), ("omega", 3), ("alpha", 1), ("alpha_rate", 1), ("wheel", 3), ("q_c", 4),
               ("omega_c", 3))


def _starts(slots) -> tuple[dict, int]:
    """({name: first index}, total size) of consecutive ``(name, size)`` slots."""
    starts, start = {}, 0
    for name, n in slots:
        starts[name] = start
        start += n
    return starts, start


_RIGID_STARTS, N_RIGID = _starts(RIGID_SLOTS)
Q, OMEGA, ALPHA, ALPHA_RATE, WHEEL, Q_C, OMEGA_C = (_RIGID_STARTS[name] for name, _ in RIGID_SLOTS)


@dataclass(frozen=True)
class StateLayout:
    """Named slices of y (module docstring); ``alpha`` and ``alpha_rate`` are integer indices."""

    q: slice
    omega: slice
    alpha: int
    alpha_rate: int
    wheel: slice
    q_c: slice
    omega_c: slice
    eta: slice
    eta_rate: slice
    controller: slice  # the continuous controller block's states
    size: int

    @classmethod
    def build(cls, n_tau: int, n_rho: int, n_controller: int = 0) -> "StateLayout":
        """The layout for n_τ, n_ρ modes and ``n_controller`` controller-block states."""
        n_e = n_tau + n_rho
        sizes = (*RIGID_SLOTS, ("eta", n_e), ("eta_rate", n_e), ("controller", int(n_controller)))
        starts, size = _starts(sizes)
        slots = {name: slice(starts[name], starts[name] + n) for name, n in sizes}
        return cls(slots["q"], slots["omega"], ALPHA, ALPHA_RATE, slots["wheel"], slots["q_c"], slots["omega_c"],
                   slots["eta"], slots["eta_rate"], slots["controller"], size)


def initial_vector(layout: StateLayout, initial: InitialState) -> np.ndarray:
    """y(0) from the Eq 9 initial state (commanded attitude = identity, controller at rest)."""
    L = layout
    y = np.zeros(L.size)
    y[L.q] = rotation_quaternion(initial.attitude_error_rad)
    y[L.q_c] = (0.0, 0.0, 0.0, 1.0)
    y[L.omega] = initial.body_rate_rad_s
    y[L.alpha], y[L.alpha_rate] = initial.alpha_rad, initial.alpha_rate_rad_s
    y[L.wheel] = initial.wheel_momentum
    n_e = L.eta.stop - L.eta.start
    for key, sl in (("eta", L.eta), ("eta_rate", L.eta_rate)):
        v = getattr(initial, key)
        if v is not None:
            v = np.asarray(v, dtype=float)
            check(v.shape == (n_e,) and np.all(np.isfinite(v)), SimulationInputError,
                  f"initial.{key} (shape)", v.shape, f"finite ({n_e},) = n_τ + n_ρ")
            y[sl] = v
    check(bool(np.all(np.isfinite(y))), SimulationInputError, "initial", initial, "finite values")
    return y
