"""The two flexible telescopes about B* as the simulation and the linear model see them.

Frames and units: {B} = t frame of the transmitter τ at the system CM B*; the receiver ρ is
{B} turned by the gimbal angle α about t1 (brm_dyn.spacecraft.frames, Eq 18). kg·m², rad/s; modal
coordinates η (the thesis's q_τ, q_ρ) of unit modal mass, coupling C_b = the rotation columns
(rx, ry, rz) of each body's M_AEO (Eq 16–18, about B* in {B}, kg^½·m).

I_S(α) = I_τ* + J_ρ(α) (II.B.1), J_ρ(α) = ᵗC^ρ J′_ρ ^ρC^t. The receiver's coupling is fixed in
ρ for an FE set, C_ρ(α) = C̃_ρ ^ρC^t(α); the thesis used Figure 14 for every α (constant).
The Eq 22 algebraic loop is solvable only if I_S − Σ C_bᵀ C_b is positive definite, false
for the unscaled Figure 14 coupling (brm_dyn.freefree.thesis_case), hence ``coupling_scale``.
"""

from dataclasses import dataclass

import numpy as np

from brm_dyn.freefree.coupling import bound_ratio, thesis_bounds
from brm_dyn.errors import SimulationInputError, check
from brm_dyn.freefree.fe_case import fe_system
from brm_dyn.spacecraft.frames import rotation_rho_from_B_and_derivative
from brm_dyn.spacecraft.layout import Layout
from brm_dyn.freefree.thesis_case import figure11_about_b_star
from modal_data.thesis_sets import thesis_modal_sets

CHECK_ANGLES = np.linspace(0.0, 2.0 * np.pi, 37)
# The thesis-faithful preset's coupling: Figure 14's pattern at this fraction of its largest
# physical scale (Figure 14 itself is ~1e2 × too large; CSI-NOTES "bench plant").
THESIS_PRESET_COUPLING_FRACTION = 0.5


@dataclass(frozen=True, eq=False)  # arrays: identity equality and hash (linear model caches)
class Plant:
    """The two flexible telescopes about B* (module docstring).

    I_tau_B (3, 3): transmitter inertia about B*, t frame (kg·m²); J_rho (3, 3): receiver
    inertia about B*, ρ frame; omega_* (n_b,): cantilever ω (rad/s); C_tau (n_τ, 3): rotation
    columns of M_τEO ({B}); C_rho (n_ρ, 3): rotation columns of M_ρEO at α = 0 (ρ = {B} there);
    receiver_coupling_rotates: C_ρ(α) = C_rho ^ρC^t(α) (FE sets) or constant (thesis)."""

    I_tau_B: np.ndarray
    J_rho: np.ndarray
    omega_tau: np.ndarray
    omega_rho: np.ndarray
    C_tau: np.ndarray
    C_rho: np.ndarray
    receiver_coupling_rotates: bool
    name: str = "plant"

    def __post_init__(self):
        for key in ("I_tau_B", "J_rho"):
            a = np.asarray(getattr(self, key), dtype=float)
            ok = a.shape == (3, 3) and np.all(np.isfinite(a)) and np.allclose(a, a.T, atol=1e-9 * np.abs(a).max())
            check(ok and np.linalg.eigvalsh(a)[0] > 0, SimulationInputError, key,
                  a.tolist() if a.size == 9 else a.shape, "a symmetric positive definite 3 × 3 (kg·m²)")
        for w, c in (("omega_tau", "C_tau"), ("omega_rho", "C_rho")):
            om, cc = np.asarray(getattr(self, w), float), np.asarray(getattr(self, c), float)
            check(om.ndim == 1 and np.all(np.isfinite(om)) and np.all(om > 0), SimulationInputError,
                  w, om.tolist(), "a 1-D array of ω > 0 (rad/s)")
            check(cc.shape == (om.size, 3) and np.all(np.isfinite(cc)), SimulationInputError,
                  f"{c} (shape)", cc.shape, f"finite ({om.size}, 3)")
        worst = min(np.linalg.eigvalsh(self.effective_inertia(a))[0] for a in CHECK_ANGLES)
        check(worst > 0, SimulationInputError, f"{self.name}: coupling (I_S − Σ CᵀC has eigenvalue "
              f"{worst:.4g} kg·m²)", f"bound ratio {self.bound_ratio():.4g}",
              "a coupling with Σ_b C_bᵀ C_b < I_S(α) at every α (bound ratio < 1)")

    @property
    def n_tau(self) -> int:
        return self.omega_tau.size

    @property
    def n_rho(self) -> int:
        return self.omega_rho.size

    def modal_damping(self, zeta=0.0) -> np.ndarray:
        """ζ per mode (n_τ + n_ρ,), transmitter first: ``zeta`` a scalar for every mode or one
        value per mode (dimensionless, finite, ≥ 0); else SimulationInputError naming it."""
        z = np.asarray(zeta, float)
        n = self.n_tau + self.n_rho
        check(z.ndim == 0 or z.shape == (n,), SimulationInputError, "zeta", z.tolist(),
              f"a scalar or one modal damping ratio per mode ({n}: {self.n_tau} transmitter, {self.n_rho} receiver)")
        z = np.broadcast_to(z, (n,)).copy()
        check(bool(np.all(np.isfinite(z)) and np.all(z >= 0)), SimulationInputError, "zeta", z.tolist(),
              "finite modal damping ratios ≥ 0")
        return z

    def receiver_rotation(self, alpha: float) -> tuple[np.ndarray, np.ndarray]:
        """(R, dR/dα): the map of t components onto the frame the receiver coupling is fixed in."""
        if self.receiver_coupling_rotates:
            return rotation_rho_from_B_and_derivative(alpha)
        return np.eye(3), np.zeros((3, 3))

    def inertia(self, alpha: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(I_S(α), J_ρ(α), dJ_ρ/dα) in t components about B* (kg·m²)."""
        C, dC = rotation_rho_from_B_and_derivative(alpha)
        J = C.T @ self.J_rho @ C
        return self.I_tau_B + J, J, dC.T @ self.J_rho @ C + C.T @ self.J_rho @ dC

    def effective_inertia(self, alpha: float) -> np.ndarray:
        """I_S(α) − C_τᵀ C_τ − C_ρ(α)ᵀ C_ρ(α): the inertia left after the modes (kg·m²)."""
        c_rho = self.C_rho @ self.receiver_rotation(alpha)[0]
        return self.inertia(alpha)[0] - self.C_tau.T @ self.C_tau - c_rho.T @ c_rho

    def bound_ratio(self, alpha: float = 0.0) -> float:
        """λ_max(Σ CᵀC, I_S(α)) (brm_dyn.freefree.coupling.bound_ratio): < 1 is physical."""
        c = np.vstack([self.C_tau, self.C_rho @ self.receiver_rotation(alpha)[0]])
        return bound_ratio(c, self.inertia(alpha)[0])


def thesis_plant(coupling_scale: float = 1.0, layout: Layout | None = None,
                 with_coupling: bool = True) -> Plant:
    """Figure 17 single-body ω, Figure 14 M_AEO × ``coupling_scale`` for both bodies (constant
    in {B}), Figure 11 closed-form inertia in ``layout`` (default layout). Figure 14 itself
    (scale 1) has bound ratio ≈ 1e4 and is rejected; ``max_thesis_coupling_scale`` gives the
    largest physical scale."""
    check(np.isfinite(coupling_scale) and coupling_scale >= 0, SimulationInputError,
          "coupling_scale", coupling_scale, "a finite number ≥ 0")
    I_tau, J_rho = figure11_about_b_star(layout)
    sets = thesis_modal_sets()
    s = coupling_scale * float(with_coupling)
    return Plant(I_tau, J_rho, sets["transmitter"].omega_rad_s, sets["receiver"].omega_rad_s,
                 s * sets["transmitter"].M_AE, s * sets["receiver"].M_AE, False,
                 f"thesis (Figure 14 x {s:g})")


def max_thesis_coupling_scale(layout: Layout | None = None) -> float:
    """The scale s at which I_S − s² Σ CᵀC (Figure 14, α = 0) becomes singular: 1/√(the
    spacecraft bound ratio of :func:`brm_dyn.freefree.coupling.thesis_bounds`)."""
    return float(1.0 / np.sqrt(thesis_bounds(layout)["spacecraft"]))


def fe_plant(sets: dict, layout: Layout | None = None, n_modes: int | None = None) -> Plant:
    """The plant of two FE modal sets (about their attachment points A, 6 columns; see
    brm_dyn.freefree.fe_case): rotation blocks of M_ARO and rotation columns of M_AEO at α = 0."""
    system, _, _, omega = fe_system(sets, layout, [0.0], n_modes)
    return Plant(system.transmitter.M_ARO[0, 3:, 3:], system.receiver.M_ARO[0, 3:, 3:],
                 omega["transmitter"], omega["receiver"], system.transmitter.M_AEO[0, :, 3:],
                 system.receiver.M_AEO[0, :, 3:], True,
                 f"fe ({sets['transmitter'].name}, {sets['receiver'].name})")




def thesis_preset_plant(layout: Layout | None = None) -> Plant:
    """The thesis-faithful preset's plant: Figure 17 ω (= 2π × Figure 13's first five modes),
    Figure 14 × THESIS_PRESET_COUPLING_FRACTION of its largest physical scale."""
    return thesis_plant(THESIS_PRESET_COUPLING_FRACTION * max_thesis_coupling_scale(layout), layout)
