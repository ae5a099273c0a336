"""Frames of the thesis (II.B.1, Eq 14, 18): {B} = the transmitter's t frame (t1, t2, t3) at
the system centre of mass B*; the receiver frame ρ is {B} rotated by the gimbal angle α about
t1. Components transform as v_ρ = ^ρC^B v_B with (Eq 18)

    ^ρC^B(α) = [[1, 0, 0], [0, cos α, sin α], [0, −sin α, cos α]],   ᵗC^ρ = (^ρC^B)ᵀ.
"""

import numpy as np


def rotation_rho_from_B(alpha) -> np.ndarray:
    """^ρC^B(α) (Eq 18) for an array of angles (rad): shape alpha.shape + (3, 3)."""
    a = np.asarray(alpha, dtype=float)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros(a.shape + (3, 3))
    out[..., 0, 0] = 1.0
    out[..., 1, 1], out[..., 1, 2] = c, s
    out[..., 2, 1], out[..., 2, 2] = -s, c
    return out
