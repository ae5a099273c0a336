"""Rigid-body inertia of the two telescopes and of the spacecraft (thesis section II.B.1).

Conventions (SI units, inertia tensors, the 6 × 6 rigid mass M_AR about a point A, DOF order
(tx, ty, tz, rx, ry, rz)) are those of ``brm_kernel.rigid_body``, whose formulas this module uses.

Spacecraft (II.B.1), in the t frame {B} at the system centre of mass B*:
    I_ρ(α) = ᵗC^ρ I′_ρ ^ρC^ᵗ,
    I_S(α) = I_τ + I_ρ(α) + m_τ P(r_τ) + m_ρ P(r_ρ(α)),   P(r) = |r|² 1 − r rᵀ,
with r_b the vector between B* and body b's centre of mass in {B} components.
"""

from dataclasses import dataclass

import numpy as np

from brm_dyn.errors import InertiaError, check
from brm_dyn.spacecraft.frames import rotation_rho_from_B
from brm_kernel.rigid_body import hollow_cylinder_inertia, mass_properties, parallel_axis, rigid_mass_matrix


@dataclass(frozen=True)
class RigidBody:
    """Mass (kg), centre of mass relative to the reference point (m) and inertia about the
    centre of mass (kg·m²), both in the body frame."""

    mass_kg: float
    cm_offset_m: np.ndarray  # (3,) CM − reference point
    inertia_cm: np.ndarray  # (3, 3)

    def rigid_mass_about_reference(self) -> np.ndarray:
        """The 6 × 6 M_AR about the reference point (``brm_kernel.rigid_body.rigid_mass_matrix``)."""
        return rigid_mass_matrix(self.mass_kg, self.cm_offset_m, self.inertia_cm)


def rigid_body_from_mass_matrix(M_AR, name: str = "M_AR", rtol: float = 1e-8) -> RigidBody:
    """Mass, CM offset from A and inertia about the CM extracted from a 6 × 6 M_AR about A.

    m = tr(M_tt)/3, S(c) = M_rt / m, I_cm = M_rr − m P(c). Raises InertiaError unless M_AR is
    symmetric, its translational block is m·1 with m > 0, its coupling block is skew and the
    inertia about the CM is positive definite (all to ``rtol``)."""
    M = np.asarray(M_AR, dtype=float)
    check(M.shape == (6, 6) and np.all(np.isfinite(M)), InertiaError, f"{name} (shape)", M.shape,
          "finite 6 × 6 array")
    scale = np.max(np.abs(M))
    check(np.allclose(M, M.T, rtol=0.0, atol=rtol * scale), InertiaError, f"{name} (symmetry)",
          float(np.max(np.abs(M - M.T))), f"|M − Mᵀ| ≤ {rtol} · max|M|")
    m = np.trace(M[:3, :3]) / 3.0
    check(m > 0 and np.allclose(M[:3, :3], m * np.eye(3), rtol=0.0, atol=rtol * m), InertiaError,
          f"{name}[:3, :3]", M[:3, :3].tolist(), "m · identity with m > 0 (kg)")
    s = M[3:, :3] / m
    check(np.allclose(s, -s.T, rtol=0.0, atol=rtol * max(1.0, np.max(np.abs(s)))), InertiaError,
          f"{name}[3:, :3]", M[3:, :3].tolist(), "m · S(c), a skew matrix (kg·m)")
    m, c, i_cm = mass_properties(M)
    check(np.linalg.eigvalsh(i_cm)[0] > 0, InertiaError, f"{name}[3:, 3:] − m P(c)",
          np.linalg.eigvalsh(i_cm).tolist(), "positive definite inertia about the CM (kg·m²)")
    return RigidBody(float(m), c, i_cm)


def hollow_cylinder(mass_kg: float, inner_diameter_m: float, outer_diameter_m: float,
                    length_m: float) -> RigidBody:
    """Closed-form uniform hollow cylinder about its base centre (axis z, base face z = 0, CM at
    (0, 0, L/2)); inertia about the CM by ``brm_kernel.rigid_body.hollow_cylinder_inertia``."""
    check(mass_kg > 0, InertiaError, "mass_kg", mass_kg, "> 0 kg")
    check(0 <= inner_diameter_m < outer_diameter_m, InertiaError, "inner_diameter_m",
          inner_diameter_m, f"[0, outer_diameter_m = {outer_diameter_m}) m")
    check(length_m > 0, InertiaError, "length_m", length_m, "> 0 m")
    return RigidBody(mass_kg, np.array([0.0, 0.0, 0.5 * length_m]),
                     hollow_cylinder_inertia(mass_kg, 0.5 * inner_diameter_m, 0.5 * outer_diameter_m, length_m))


@dataclass(frozen=True)
class SpacecraftInertia:
    """II.B.1 at each gimbal angle: I_τ (3, 3), I_ρ(α) (n_α, 3, 3), I_S(α) (n_α, 3, 3), all
    about the respective centres of mass in {B} (kg·m²); system mass (kg)."""

    alpha_rad: np.ndarray
    I_tau: np.ndarray
    I_rho: np.ndarray
    I_S: np.ndarray
    mass_kg: float


def spacecraft_inertia(layout, bodies: dict, alpha) -> SpacecraftInertia:
    """The spacecraft's rotational inertia over the gimbal angle (thesis II.B.1).

    Parameters
    ----------
    layout : :class:`brm_dyn.spacecraft.layout.Layout`.
    bodies : {"transmitter": RigidBody, "receiver": RigidBody} about each body's attachment
        point A (e.g. from ``rigid_body_from_mass_matrix(M_AR)``).
    alpha : gimbal angles (rad).

    Returns
    -------
    SpacecraftInertia: I_τ, I_ρ(α) = ᵗC^ρ I′_ρ ^ρC^ᵗ and I_S(α) (kg·m²), in {B}, I_S about B*."""
    alpha = np.atleast_1d(np.asarray(alpha, dtype=float))
    tau, rho = bodies["transmitter"], bodies["receiver"]
    r_tau = layout.cm_position("transmitter", tau)  # {B}, fixed
    r_rho_rho = layout.cm_position("receiver", rho)  # ρ components, fixed (Eq 14)
    C_rho_from_B = rotation_rho_from_B(alpha)  # ^ρC^B
    C_B_from_rho = np.swapaxes(C_rho_from_B, -1, -2)  # ᵗC^ρ
    I_rho = C_B_from_rho @ rho.inertia_cm @ C_rho_from_B
    r_rho = np.einsum("aij,j->ai", C_B_from_rho, r_rho_rho)
    I_S = (tau.inertia_cm + parallel_axis(tau.mass_kg, r_tau))[None] + I_rho \
        + parallel_axis(rho.mass_kg, r_rho)
    return SpacecraftInertia(alpha, tau.inertia_cm.copy(), I_rho, I_S, tau.mass_kg + rho.mass_kg)
