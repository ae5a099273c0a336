"""Quaternions, scalar last, and the attitude-error measures of the simulation (Wie).

q = (e sin(φ/2), cos(φ/2)) is the attitude of a body frame relative to inertial; C(q) =
(q4² − |q_v|²) 1 + 2 q_v q_vᵀ − 2 q4 S(q_v) maps inertial to body components; kinematics
q̇ = ½ (q4 ω − ω × q_v, −ω·q_v) for the body rate ω (rad/s, body components). The error
quaternion q_E of an attitude q relative to a command q_c has C(q_E) = C(q) C(q_c)ᵀ.

Angles are computed with atan2 of a sine and a cosine part, never arccos of a number near 1:
arccos(1 − ε) loses everything below ~1.5e-8 rad in double precision (that is where the
thesis's Figure 18 angle column reads "0"); the forms here are exact to rounding at 1e-12 rad.
"""

import numpy as np

from brm_kernel.rigid_body import skew

E1 = np.array([1.0, 0.0, 0.0])


def quaternion_dcm(q) -> np.ndarray:
    """C(q) (3, 3): inertial → body components (module docstring)."""
    v, s = np.asarray(q[:3], dtype=float), float(q[3])
    return (s * s - v @ v) * np.eye(3) + 2.0 * np.outer(v, v) - 2.0 * s * skew(v)


def error_quaternion(q_command, q) -> np.ndarray:
    """q_E with C(q_E) = C(q) C(q_c)ᵀ: the attitude q relative to the command q_c; q and
    q_command (..., 4), batched over leading axes."""
    c = np.asarray(q_command, dtype=float)
    q = np.asarray(q, dtype=float)
    c1, c2, c3, c4 = np.moveaxis(c, -1, 0)
    q1, q2, q3, q4 = np.moveaxis(q, -1, 0)
    return np.stack([c4 * q1 + c3 * q2 - c2 * q3 - c1 * q4,
                     -c3 * q1 + c4 * q2 + c1 * q3 - c2 * q4,
                     c2 * q1 - c1 * q2 + c4 * q3 - c3 * q4,
                     c1 * q1 + c2 * q2 + c3 * q3 + c4 * q4], axis=-1)


def rotation_quaternion(rotation_vector) -> np.ndarray:
    """The quaternion of a rotation by |φ| about φ/|φ| (φ in rad)."""
    phi = np.asarray(rotation_vector, dtype=float)
    a = float(np.linalg.norm(phi))
    axis = phi / a if a > 0 else E1
    return np.concatenate([axis * np.sin(0.5 * a), [np.cos(0.5 * a)]])


def error_angle(q_error) -> np.ndarray:
    """The full rotation angle between actual and commanded attitude, 2 atan2(|q_E,v|, |q_E4|)
    (rad, in [0, π]); q_error (..., 4)."""
    q = np.asarray(q_error, dtype=float)
    return 2.0 * np.arctan2(np.linalg.norm(q[..., :3], axis=-1), np.abs(q[..., 3]))


def rotation_vector(q_error) -> np.ndarray:
    """φ (..., 3) rad with q_E = rotation_quaternion(φ), |φ| ≤ π (the error's t components)."""
    q = np.asarray(q_error, dtype=float)
    q = q * np.where(q[..., 3:] < 0, -1.0, 1.0)
    s = np.linalg.norm(q[..., :3], axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[..., 3:])
    # angle / s → 2 / q4 as s → 0 (no 0/0 at an exact zero error)
    scale = np.where(s > 0, angle / np.where(s > 0, s, 1.0), 2.0 / q[..., 3:])
    return scale * q[..., :3]


def axis_pointing_angle(q_error, axis: int) -> np.ndarray:
    """Angle (rad) between the commanded and the actual direction of body axis ``axis``
    (0, 1, 2 for t1, t2, t3): atan2(|b × C(q_E)ᵀ b|, b·C(q_E)ᵀ b) with b the unit axis.
    Rotations about b itself do not move it: the t2 angle sees the t1 and t3 error components."""
    q = np.asarray(q_error, dtype=float)
    v, s = q[..., :3], q[..., 3]
    b = np.zeros(3)
    b[axis] = 1.0
    # C(q)ᵀ b = (s² − v·v) b + 2 (v·b) v + 2 s v × b
    vb = v[..., axis]
    d = ((s * s - np.sum(v * v, axis=-1))[..., None] * b + 2.0 * vb[..., None] * v
         + 2.0 * s[..., None] * np.cross(v, b))
    return np.arctan2(np.linalg.norm(np.cross(b, d), axis=-1), d[..., axis])
