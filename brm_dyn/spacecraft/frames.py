"""Frames of the thesis (II.B.1, Eq 14, 18): {B} = the transmitter's t frame (t1, t2, t3) at
the system centre of mass B*; the receiver frame ρ is {B} rotated by the gimbal angle α about
t1. Components transform as v_ρ = ^ρC^B v_B with (Eq 18)

    ^ρC^B(α) = [[1, 0, 0], [0, cos α, sin α], [0, −sin α, cos α]],   ᵗC^ρ = (^ρC^B)ᵀ.
"""

import numpy as np


def _eq18(one, c, s) -> np.ndarray:
    """[[one, 0, 0], [0, c, s], [0, −s, c]] for arrays ``c``, ``s`` of one shape: shape + (3, 3)."""
    out = np.zeros(np.shape(c) + (3, 3))
    out[..., 0, 0] = one
    out[..., 1, 1], out[..., 1, 2] = c, s
    out[..., 2, 1], out[..., 2, 2] = -s, c
    return out


def rotation_rho_from_B(alpha) -> np.ndarray:
    """^ρC^B(α) (Eq 18) for an array of angles (rad): shape alpha.shape + (3, 3)."""
    a = np.asarray(alpha, dtype=float)
    return _eq18(1.0, np.cos(a), np.sin(a))


def rotation_rho_from_B_and_derivative(alpha) -> tuple[np.ndarray, np.ndarray]:
    """(^ρC^B(α), d ^ρC^B/dα) (Eq 18 and its derivative, 1/rad) for an array of angles (rad),
    each of shape alpha.shape + (3, 3): the derivative is Eq 18's pattern with (1, cos α, sin α)
    replaced by their derivatives (0, −sin α, cos α)."""
    a = np.asarray(alpha, dtype=float)
    c, s = np.cos(a), np.sin(a)
    return _eq18(1.0, c, s), _eq18(0.0, -s, c)
