"""The engagement a simulation runs: the Eq 10 command profile and the Eq 9 initial state.

Units: rad/s² for the commanded accelerations, rad/s for the frequencies of Eq 10 (t frame,
axis order t1, t2, t3), rad and rad/s for angles and rates, N·m·s for wheel momentum.
"""

from dataclasses import dataclass

import numpy as np

# Figure 18–32: "the initial pointing error was 10 nanoradians". The thesis does not say about
# which axis; the preset takes t1 (the gimbal axis). The choice matters only through the ringing
# it leaves at 20 s: about t1 or t3 the Figure 18 rate column's well-damped rows (K ≥ 1.28e6)
# round to the thesis's; about t2, or split over the axes, the t2-coupled modes ring 15–30 %
# above the tracking lag (brm.report's control-structure section shows the numbers).
THESIS_INITIAL_ERROR_RAD = 1e-8
THESIS_DURATION_S = 20.0


@dataclass(frozen=True)
class CommandProfile:
    """Eq 10: ω̇_c,i(t) = a_i sin(f_i t) (rad/s², t frame) and α̈(t) = a_α sin(f_α t)."""

    rate_amplitudes: tuple = (0.308e-5, 7.896e-5, -1.097e-5)  # rad/s²
    rate_frequencies: tuple = (0.0079, 0.0126, 0.0105)  # rad/s
    gimbal_amplitude: float = 1.1484e-4  # rad/s²
    gimbal_frequency: float = 0.0209  # rad/s

    def as_array(self) -> np.ndarray:
        """(a_1, a_2, a_3, f_1, f_2, f_3, a_α, f_α): the packed form the right-hand side reads."""
        return np.array([*self.rate_amplitudes, *self.rate_frequencies, self.gimbal_amplitude,
                         self.gimbal_frequency], dtype=float)


THESIS_PROFILE = CommandProfile()
HOLD = CommandProfile((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0.0)


@dataclass(frozen=True)
class InitialState:
    """Eq 9 by default (q_τ = q_c = (0, 0, 0, 1), ω = 0, α = α̇ = 0); ``attitude_error_rad``
    is the rotation vector of the attitude relative to the command (thesis: 10 nrad);
    ``body_rate_rad_s`` the body angular velocity ω (rad/s, t components) — not a modal ω."""

    attitude_error_rad: tuple = (0.0, 0.0, 0.0)
    body_rate_rad_s: tuple = (0.0, 0.0, 0.0)
    alpha_rad: float = 0.0
    alpha_rate_rad_s: float = 0.0
    wheel_momentum: tuple = (0.0, 0.0, 0.0)  # N·m·s, t frame
    eta: np.ndarray | None = None  # (n_τ + n_ρ,) modal coordinates
    eta_rate: np.ndarray | None = None


THESIS_INITIAL = InitialState(attitude_error_rad=(THESIS_INITIAL_ERROR_RAD, 0.0, 0.0))
