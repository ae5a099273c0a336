"""Eq 15–18 properties over random geometry and angles (hypothesis)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from brm_dyn.errors import FreeFreeInputError
from brm_dyn.spacecraft.frames import rotation_rho_from_B, rotation_rho_from_B_and_derivative
from brm_dyn.spacecraft.inertia import RigidBody
from brm_dyn.spacecraft.layout import side_by_side_layout
from brm_dyn.spacecraft.transforms import body_transformation, offset_matrix, transform_to_body

finite = st.floats(-3.0, 3.0, allow_nan=False)
vec = st.tuples(finite, finite, finite).map(np.array)


@st.composite
def geometry(draw):
    bodies, attach = {}, {}
    for b in ("transmitter", "receiver"):
        m = draw(st.floats(10.0, 5000.0))
        q, _ = np.linalg.qr(np.array(draw(st.lists(finite, min_size=9, max_size=9))).reshape(3, 3) + 4 * np.eye(3))
        i_cm = q @ np.diag(draw(st.lists(st.floats(1.0, 1e4), min_size=3, max_size=3))) @ q.T
        bodies[b] = RigidBody(m, draw(vec), i_cm)
        attach[b] = draw(vec)
    layout = side_by_side_layout({b: r.mass_kg for b, r in bodies.items()},
                                 {b: r.cm_offset_m for b, r in bodies.items()},
                                 draw(st.floats(0.5, 10.0)), attach)
    alpha = np.array(draw(st.lists(st.floats(-7.0, 7.0), min_size=1, max_size=6)))
    return layout, bodies, alpha


def _system(layout, bodies, alpha, n_modes=2):
    rng = np.random.default_rng(0)
    M_AR = {b: r.rigid_mass_about_reference() for b, r in bodies.items()}
    M_AE = {b: rng.normal(size=(n_modes, 6)) for b in bodies}
    return transform_to_body(layout, M_AR, M_AE, alpha), M_AE


@settings(max_examples=40, deadline=None)
@given(geometry())
def test_transform_properties(geo):
    layout, bodies, alpha = geo
    system, M_AE = _system(layout, bodies, alpha)
    T = system.receiver.T
    eye = np.broadcast_to(np.eye(3), T.shape[:1] + (3, 3))
    for blk in (T[:, :3, :3], T[:, 3:, 3:]):
        np.testing.assert_allclose(blk @ np.swapaxes(blk, 1, 2), eye, atol=1e-12)
    np.testing.assert_array_equal(T[:, 3:, :3], 0.0)
    M = system.M_ARO
    np.testing.assert_allclose(M, np.swapaxes(M, 1, 2), rtol=0, atol=1e-9 * np.abs(M).max())
    assert np.all(np.linalg.eigvalsh(M)[:, 0] > 0)
    m_tot = sum(r.mass_kg for r in bodies.values())
    np.testing.assert_allclose(M[:, :3, :3], m_tot * eye, rtol=0, atol=1e-12 * m_tot)
    # first moment about B* vanishes: B* is the centre of mass at every α
    assert np.abs(M[:, :3, 3:]).max() <= 1e-9 * m_tot * max(1.0, np.abs(layout.receiver.origin_m).max())
    np.testing.assert_allclose(system.receiver.M_AEO, M_AE["receiver"][None] @ T)


@settings(max_examples=25, deadline=None)
@given(geometry(), vec, vec, vec)
def test_T_moves_rigid_motion_to_the_body_frame(geo, u, theta, xi):
    """A rigid motion (U^t, θ) of {B} at B*: the body point ξ moves by C(U^t + θ × p_B(ξ)),
    and Eq 15 gives the same through U_A = T U and u = U_A^t + θ_A × (ξ − A)."""
    layout, _, alpha = geo
    for body in ("transmitter", "receiver"):
        T = body_transformation(layout, body, alpha)
        C = rotation_rho_from_B(alpha) if body == "receiver" else np.broadcast_to(np.eye(3), alpha.shape + (3, 3))
        U_A = T @ np.concatenate([u, theta])
        a = layout.placement(body).attachment_m
        p_B = np.einsum("aji,j->ai", C, layout.placement(body).origin_m + xi)
        expected = np.einsum("aij,aj->ai", C, u + np.cross(theta, p_B))
        np.testing.assert_allclose(U_A[:, :3] + np.cross(U_A[:, 3:], xi - a), expected, atol=1e-10)
        np.testing.assert_allclose(U_A[:, 3:], np.einsum("aij,j->ai", C, theta), atol=1e-12)


@settings(deadline=None)  # no wall-clock limit on a shared CI machine
@given(vec, vec)
def test_eq15_R_is_theta_cross_r(r, theta):
    np.testing.assert_allclose(offset_matrix(r) @ theta, np.cross(theta, r), atol=1e-12)


@pytest.mark.parametrize("alpha", [0.0, 0.7, 2.5])
def test_T_rho_is_eq18_as_printed(alpha):
    rng = np.random.default_rng(1)
    bodies = {b: RigidBody(100.0 + 50 * k, rng.normal(size=3), np.eye(3)) for k, b in enumerate(("transmitter", "receiver"))}
    layout = side_by_side_layout({b: r.mass_kg for b, r in bodies.items()},
                                 {b: r.cm_offset_m for b, r in bodies.items()}, 3.0)
    T = body_transformation(layout, "receiver", [alpha])[0]
    c, s = np.cos(alpha), np.sin(alpha)
    x, y, z = rotation_rho_from_B(alpha).T @ layout.attachment_position("receiver")  # {B} comps
    printed = np.array([[1, 0, 0, 0, z, -y], [0, c, s, y * s - z * c, -x * s, x * c],
                        [0, -s, c, y * c + z * s, -x * c, -x * s], [0, 0, 0, 1, 0, 0],
                        [0, 0, 0, 0, c, s], [0, 0, 0, 0, -s, c]])
    np.testing.assert_allclose(T, printed, atol=1e-14)


def test_eq18_and_its_derivative_for_one_angle_and_for_many():
    """The derivative against a central difference (error O(h²) ≈ 1e-10), one angle against the
    vectorized call, and ^ρC^B orthogonal with det 1."""
    alpha, h = np.linspace(-4.0, 4.0, 9), 1e-5
    C, dC = rotation_rho_from_B_and_derivative(alpha)
    np.testing.assert_array_equal(C, rotation_rho_from_B(alpha))
    fd = (rotation_rho_from_B(alpha + h) - rotation_rho_from_B(alpha - h)) / (2 * h)
    np.testing.assert_allclose(dC, fd, atol=1e-9)
    c1, d1 = rotation_rho_from_B_and_derivative(float(alpha[3]))
    assert c1.shape == (3, 3) and np.array_equal(c1, C[3]) and np.array_equal(d1, dC[3])
    np.testing.assert_allclose(C @ np.swapaxes(C, -1, -2), np.broadcast_to(np.eye(3), C.shape), atol=1e-15)
    np.testing.assert_allclose(np.linalg.det(C), 1.0, rtol=1e-15)


def test_bad_shapes_name_the_matrix():
    bodies = {b: RigidBody(100.0, np.zeros(3), np.eye(3)) for b in ("transmitter", "receiver")}
    layout = side_by_side_layout({b: 100.0 for b in bodies}, {b: np.zeros(3) for b in bodies})
    M_AR = {b: r.rigid_mass_about_reference() for b, r in bodies.items()}
    with pytest.raises(FreeFreeInputError, match=r"M_AE\['receiver'\]"):
        transform_to_body(layout, M_AR, {"transmitter": np.zeros((2, 6)), "receiver": np.zeros((2, 3))}, [0.0])
    with pytest.raises(FreeFreeInputError, match="alpha"):
        transform_to_body(layout, M_AR, {b: np.zeros((2, 6)) for b in bodies}, [np.inf])
