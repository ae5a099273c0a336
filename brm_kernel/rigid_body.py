"""Rigid-body mass properties, the one home shared by the FE stage and the dynamics.

Conventions: SI units (kg, m, kg·m²); inertia tensors I = ∫ρ(|r|²1 − r rᵀ) dV (positive
diagonal, products of inertia with the minus sign included, as the thesis writes I_τ). A 6 × 6
rigid mass about a point A has DOF order (tx, ty, tz, rx, ry, rz) and, for rigid motion
u(x) = u_A + θ × (x − A), i.e. u = G q with G = [1, −S(x − A)], the blocks of M = ∫ρ Gᵀ G dV:

    M_AR = [[m 1, −m S(c)], [m S(c), I_cm + m P(c)]],   c = CM − A,   P(c) = |c|² 1 − c cᵀ,

which is what Eq 13's Φ_Rᵀ M_II Φ_R + … + M_AA gives for a rigid attachment.

>>> import numpy as np
>>> bool(np.allclose(skew([1.0, 2.0, 3.0]) @ [4.0, 5.0, 6.0], np.cross([1, 2, 3], [4, 5, 6])))
True
"""

import numpy as np


def skew(r) -> np.ndarray:
    """S(r) with S(r) v = r × v, for r of shape (..., 3); returns shape (..., 3, 3)."""
    r = np.asarray(r, dtype=float)
    s = np.zeros(r.shape[:-1] + (3, 3))
    s[..., 0, 1], s[..., 0, 2] = -r[..., 2], r[..., 1]
    s[..., 1, 0], s[..., 1, 2] = r[..., 2], -r[..., 0]
    s[..., 2, 0], s[..., 2, 1] = -r[..., 1], r[..., 0]
    return s


def parallel_axis(mass: float, r) -> np.ndarray:
    """m P(r) = m (|r|² 1 − r rᵀ) (kg·m²) for r (m) of shape (..., 3): the inertia a point
    mass ``mass`` (kg) at offset r adds about the origin (thesis II.B.1 offset matrices)."""
    r = np.asarray(r, dtype=float)
    rr = np.einsum("...i,...i->...", r, r)[..., None, None]
    return mass * (rr * np.eye(3) - r[..., :, None] * r[..., None, :])


def rigid_mass_matrix(mass: float, cm_offset, inertia_cm) -> np.ndarray:
    """The 6 × 6 rigid mass M_AR (module docstring) about a point A.

    Parameters
    ----------
    mass : body mass m (kg).
    cm_offset : c = CM − A (m), shape (3,), in the body frame.
    inertia_cm : inertia tensor about the centre of mass (kg·m²), shape (3, 3), body frame.

    Returns
    -------
    (6, 6) array, DOF order (tx, ty, tz, rx, ry, rz); blocks in kg, kg·m, kg·m².

    >>> m = rigid_mass_matrix(2.0, [0.0, 0.0, 1.0], np.zeros((3, 3)))
    >>> m[0, 4].item(), m[3, 3].item(), m[5, 5].item()  # first moment m·c_z, m·c_z² about x, 0 about z
    (2.0, 2.0, 0.0)
    """
    c = np.asarray(cm_offset, dtype=float)
    out = np.zeros((6, 6))
    out[:3, :3] = mass * np.eye(3)
    out[:3, 3:] = -mass * skew(c)
    out[3:, :3] = mass * skew(c)
    out[3:, 3:] = inertia_cm + parallel_axis(mass, c)
    return out


def mass_properties(M_AR) -> tuple[float, np.ndarray, np.ndarray]:
    """The inverse of :func:`rigid_mass_matrix`: (m, c, I_cm) of a 6 × 6 rigid mass about A —
    m = tr(M_tt)/3 (kg), c = CM − A from S(c) = M_rt / m (m), I_cm = M_rr − m P(c) symmetrized
    (kg·m²). No checks (``brm_dyn.spacecraft.inertia.rigid_body_from_mass_matrix`` checks and names faults).

    >>> m, c, i = mass_properties(rigid_mass_matrix(2.0, [0.0, 0.0, 1.0], np.eye(3)))
    >>> m, c.tolist(), bool(np.allclose(i, np.eye(3)))
    (2.0, [0.0, 0.0, 1.0], True)
    """
    M = np.asarray(M_AR, dtype=float)
    m = float(np.trace(M[:3, :3]) / 3.0)
    s = M[3:, :3] / m
    c = np.array([s[2, 1], s[0, 2], s[1, 0]])
    i_cm = M[3:, 3:] - parallel_axis(m, c)
    return m, c, 0.5 * (i_cm + i_cm.T)


def hollow_cylinder_inertia(mass: float, inner_radius: float, outer_radius: float, length: float) -> np.ndarray:
    """Inertia (kg·m²) of a uniform hollow circular cylinder of ``mass`` (kg), radii and length
    (m) about its centre of mass, axis along z: diag(I_xx, I_xx, I_zz) with
    I_xx = m(3(ro² + ri²) + L²)/12, I_zz = m(ro² + ri²)/2.

    >>> hollow_cylinder_inertia(12.0, 0.0, 1.0, 1.0).diagonal().tolist()
    [4.0, 4.0, 6.0]
    """
    a2 = outer_radius**2 + inner_radius**2
    ixx = mass * (3.0 * a2 + length**2) / 12.0
    return np.diag([ixx, ixx, 0.5 * mass * a2])
