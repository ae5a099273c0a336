"""Eq 14–18: the cantilever matrices of each body moved to the spacecraft body coordinates.

Coordinates: U = (U^t, U^r) are the translation (m) and rotation (rad) of the spacecraft
body frame {B} at B*, in {B} components, DOF order (tx, ty, tz, rx, ry, rz). Each body's
attachment motion U_A (its own body frame, about its attachment point A) is (Eq 15)

    U_A = T U,   T = [[C_A, C_A R], [0, C_A]],   R = [[0, z, −y], [−z, 0, x], [y, −x, 0]],

with (x, y, z) the {B} components of the vector B* → A, so that R U^r = U^r × r (rigid
motion of A), and C_A = ^AC^B the rotation from {B} to the body frame:
- transmitter (Eq 17): C_A = 1 and r = origin_m + attachment_m ({B} = t frame);
- receiver (Eq 18): C_A = ^ρC^B(α) and r_B(α) = ᵗC^ρ(α) r_ρ with r_ρ = origin_m + attachment_m
  fixed in ρ (Eq 14). Eq 18's printed T_ρ is exactly [[C, C R(r_B)], [0, C]].
Then (Eq 16) M_AEO = M_AE T (n × 6; kg^½, kg^½·m) and M_ARO = Tᵀ M_AR T (6 × 6; kg, kg·m,
kg·m²), both about B* in {B}; the system rigid mass is M_ARO(α) = M_τRO + M_ρRO(α).
Everything is vectorized over the angle array (leading axis n_α).
"""

from dataclasses import dataclass

import numpy as np

from brm_dyn.errors import FreeFreeInputError, check
from brm_dyn.spacecraft.frames import rotation_rho_from_B
from brm_dyn.spacecraft.layout import BODIES
from brm_kernel.rigid_body import skew


def offset_matrix(r) -> np.ndarray:
    """Eq 15's R for r = (x, y, z) of shape (..., 3): R θ = θ × r, i.e. R = −S(r)."""
    return -skew(r)


def transformation(C, r_B) -> np.ndarray:
    """Eq 15: T = [[C, C R(r_B)], [0, C]] (..., 6, 6) from C = ^AC^B (..., 3, 3) and the
    {B} components r_B (..., 3) of B* → A (m)."""
    C = np.asarray(C, dtype=float)
    r_B = np.asarray(r_B, dtype=float)
    shape = np.broadcast_shapes(C.shape[:-2], r_B.shape[:-1])
    C = np.broadcast_to(C, shape + (3, 3))
    T = np.zeros(shape + (6, 6))
    T[..., :3, :3] = C
    T[..., 3:, 3:] = C
    T[..., :3, 3:] = C @ offset_matrix(r_B)
    return T


def body_transformation(layout, body: str, alpha) -> np.ndarray:
    """T_τ (Eq 17) or T_ρ(α) (Eq 18), shape (n_α, 6, 6) for the angles ``alpha`` (rad)."""
    alpha = np.atleast_1d(np.asarray(alpha, dtype=float))
    r = layout.attachment_position(body)
    if body == "transmitter":
        return transformation(np.broadcast_to(np.eye(3), alpha.shape + (3, 3)), r)
    C = rotation_rho_from_B(alpha)
    return transformation(C, np.einsum("aji,j->ai", C, r))  # r_B = ᵗC^ρ r_ρ


@dataclass(frozen=True)
class BodyMatrices:
    """One body at every angle: T (n_α, 6, 6), M_AEO (n_α, n, 6), M_ARO (n_α, 6, 6)."""

    T: np.ndarray
    M_AEO: np.ndarray
    M_ARO: np.ndarray


@dataclass(frozen=True)
class SystemMatrices:
    """Eq 16–18 for both bodies and M_ARO(α) = M_τRO + M_ρRO(α) (n_α, 6, 6), about B* in {B}."""

    alpha_rad: np.ndarray
    transmitter: BodyMatrices
    receiver: BodyMatrices
    M_ARO: np.ndarray


def _matrix(value, name: str, shape: tuple) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    ok = a.ndim == len(shape) and all(s is None or s == n for s, n in zip(shape, a.shape))
    check(ok and np.all(np.isfinite(a)), FreeFreeInputError, f"{name} (shape)", a.shape,
          f"finite array of shape {tuple('n' if s is None else s for s in shape)}")
    return a


def transform_to_body(layout, M_AR: dict, M_AE: dict, alpha) -> SystemMatrices:
    """Eq 15–18 for both bodies over the gimbal angles.

    Parameters
    ----------
    layout : :class:`brm_dyn.spacecraft.layout.Layout` (where each A sits relative to B*).
    M_AR : {body: 6 × 6 rigid mass about A in the body frame (kg, kg·m, kg·m²)}.
    M_AE : {body: n_b × 6 coupling about A in the body frame, columns (tx, ty, tz, rx, ry, rz)}.
    alpha : gimbal angles α (rad), shape (n_α,).

    Returns
    -------
    SystemMatrices: per body M_AEO = M_AE T (n_α, n_b, 6) and M_ARO = Tᵀ M_AR T (n_α, 6, 6)
    about B* in {B}, and the system rigid mass M_ARO(α) = M_τRO + M_ρRO(α)."""
    alpha = np.atleast_1d(np.asarray(alpha, dtype=float))
    check(alpha.ndim == 1 and np.all(np.isfinite(alpha)), FreeFreeInputError, "alpha",
          alpha.shape, "a finite 1-D array of angles (rad)")
    out = {}
    for body in BODIES:
        m_ar = _matrix(M_AR[body], f"M_AR[{body!r}]", (6, 6))
        m_ae = _matrix(M_AE[body], f"M_AE[{body!r}]", (None, 6))
        T = body_transformation(layout, body, alpha)
        out[body] = BodyMatrices(T, m_ae @ T, np.swapaxes(T, -1, -2) @ m_ar @ T)
    return SystemMatrices(alpha, out["transmitter"], out["receiver"],
                          out["transmitter"].M_ARO + out["receiver"].M_ARO)
