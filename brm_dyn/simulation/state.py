"""The state vector y of the nonlinear simulation, slot by slot, by name.

Slots, in order: q (4, attitude of t, scalar last), omega (3, rad/s, t components), alpha (1,
rad), alpha_rate (1, rad/s), wheel (3, h_W N·m·s), q_c (4, commanded attitude), omega_c (3,
commanded rate), eta (n_τ + n_ρ modal coordinates, transmitter first), eta_rate (the same
rates), then the continuous compensator states of axes t1, t2, t3.
"""

from dataclasses import dataclass

import numpy as np

from brm_dyn.errors import SimulationInputError, check
from brm_dyn.simulation.quaternion import rotation_quaternion
from brm_dyn.simulation.scenario import InitialState

RIGID_SLOTS = (("q", 4), ("omega", 3), ("alpha", 1), ("alpha_rate", 1), ("wheel", 3), ("q_c", 4),
               ("omega_c", 3))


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
    filters: tuple  # one slice per axis
    size: int

    @classmethod
    def build(cls, n_tau: int, n_rho: int, n_filter=(0, 0, 0)) -> "StateLayout":
        """The layout for n_τ, n_ρ modes and ``n_filter`` compensator states per axis."""
        n_e = n_tau + n_rho
        slots, start = {}, 0
        for name, n in (*RIGID_SLOTS, ("eta", n_e), ("eta_rate", n_e),
                        *((f"filter{i}", int(n)) for i, n in enumerate(n_filter))):
            slots[name] = slice(start, start + n)
            start += n
        return cls(slots["q"], slots["omega"], slots["alpha"].start, slots["alpha_rate"].start,
                   slots["wheel"], slots["q_c"], slots["omega_c"], slots["eta"], slots["eta_rate"],
                   tuple(slots[f"filter{i}"] for i in range(3)), start)


def initial_vector(layout: StateLayout, initial: InitialState) -> np.ndarray:
    """y(0) from the Eq 9 initial state (commanded attitude = identity, compensators at rest)."""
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
