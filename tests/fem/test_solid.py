"""Hex20 solid family: mesh topology, shape functions, stiffness identity against an explicit
Bᵀ D B, rigid-body modes, rigid mass (exact and trimesh), patch test and the axial rod mode
(small meshes, dense LAPACK)."""

import dataclasses

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
import trimesh

from fem.body import transmitter
from fem.element import hex20
from fem.errors import FEInputError
from fem.mesh.node_order import HEX20_NATURAL_COORDS
from fem.mesh.solid import LEVELS, interpolation, make_mesh
from fem.model import build_model, rigid_body_field
from brm_kernel.rigid_body import skew

BODY = transmitter()


@pytest.fixture(scope="module")
def small_model():
    return build_model(BODY, "solid", n_theta=8, n_r=1, n_z=2)


def test_mesh_topology_and_radii():
    nt, nr, nz = 6, 2, 3
    mesh = make_mesh(BODY, n_theta=nt, n_r=nr, n_z=nz)
    # corners + θ-edges + r-edges + z-edges of a grid closed in θ
    n_expected = 2 * nt * (nr + 1) * (nz + 1) + nt * nr * (nz + 1) + nt * (nr + 1) * nz
    assert mesh.n_nodes == n_expected
    assert mesh.cells.shape == (nt * nr * nz, 20) and mesh.cell_type == "hexahedron20"
    assert np.unique(mesh.cells).size == mesh.n_nodes  # every node used
    assert np.unique(np.round(mesh.points, 12), axis=0).shape[0] == mesh.n_nodes  # no seam duplicates
    assert all(np.unique(c).size == 20 for c in mesh.cells)
    r = np.hypot(mesh.points[:, 0], mesh.points[:, 1])
    layers = BODY.ri + BODY.thickness * np.arange(2 * nr + 1) / (2 * nr)
    assert np.abs(r[:, None] - layers).min(axis=1).max() < 1e-14
    assert mesh.points[:, 2].min() == 0.0 and mesh.points[:, 2].max() == BODY.length
    # mid-edge node 8 (edge 0-1 runs along r) and node 11 (edge 3-0 runs along θ, on the arc)
    p = mesh.points[mesh.cells]
    np.testing.assert_allclose(p[:, 8], 0.5 * (p[:, 0] + p[:, 1]), atol=1e-14)
    ang = np.arctan2(p[..., 1], p[..., 0])
    mid = ang[:, 0] + 0.5 * np.angle(np.exp(1j * (ang[:, 3] - ang[:, 0])))
    np.testing.assert_allclose(np.exp(1j * ang[:, 11]), np.exp(1j * mid), atol=1e-14)


@pytest.mark.parametrize("counts, name", [
    ({"n_theta": 2, "n_r": 1, "n_z": 1}, "n_theta"),
    ({"n_theta": 8, "n_r": 0, "n_z": 1}, "n_r"),
    ({"n_theta": 8, "n_r": 1, "n_z": 1.5}, "n_z"),
    ({"n_theta": True, "n_r": 1, "n_z": 1}, "n_theta"),
])
def test_bad_counts_raise(counts, name):
    with pytest.raises(FEInputError, match=name):
        make_mesh(BODY, **counts)


def test_levels_are_valid_meshes():
    assert set(LEVELS) == {"coarse", "default", "fine"}
    sizes = [np.prod(list(LEVELS[k].values())) for k in ("coarse", "default", "fine")]
    assert sizes == sorted(sizes)


def test_shape_functions():
    n, dn = hex20.shape_functions(HEX20_NATURAL_COORDS)
    np.testing.assert_allclose(n, np.eye(20), atol=1e-15)  # Kronecker property
    xi = np.random.default_rng(0).uniform(-1, 1, (7, 3))
    n, dn = hex20.shape_functions(xi)
    np.testing.assert_allclose(n.sum(axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(dn.sum(axis=1), 0.0, atol=1e-13)
    h = 1e-6
    fd = np.stack([(hex20.shape_functions(xi + h * e)[0] - hex20.shape_functions(xi - h * e)[0]) / (2 * h)
                   for e in np.eye(3)], axis=-1)
    np.testing.assert_allclose(dn, fd, atol=1e-9)


def test_stiffness_identity_equals_explicit_btdb():
    """The isotropic-identity Ke equals Σ w det J Bᵀ D B, with B in Voigt order (xx, yy, zz, yz,
    zx, xy; engineering shear) and D the inverted compliance, on curved elements whose nodes are
    randomly displaced (non-affine, no symmetry)."""
    mesh = make_mesh(BODY, n_theta=6, n_r=1, n_z=1)
    noise = np.random.default_rng(2).normal(scale=0.02, size=mesh.points.shape)
    mesh = dataclasses.replace(mesh, points=mesh.points + noise)
    ke, _ = hex20.element_matrices(mesh, BODY)
    xi, w = hex20.gauss_3x3x3()
    grad, det = hex20.physical_gradients(mesh.points[mesh.cells], hex20.shape_functions(xi)[1])
    b = np.zeros(grad.shape[:2] + (6, 20, 3))
    for row, (i, j) in enumerate([(0, 0), (1, 1), (2, 2), (1, 2), (2, 0), (0, 1)]):
        b[:, :, row, :, i] = grad[..., j]  # ε_ij row: ∂u_i/∂x_j + ∂u_j/∂x_i (once if i = j)
        b[:, :, row, :, j] = grad[..., i]
    b = b.reshape(grad.shape[:2] + (6, 60))
    e, nu = BODY.youngs_modulus, BODY.poisson_ratio
    compliance = np.zeros((6, 6))
    compliance[:3, :3] = -nu / e
    compliance[np.arange(3), np.arange(3)] = 1.0 / e
    compliance[np.arange(3, 6), np.arange(3, 6)] = 2.0 * (1.0 + nu) / e
    ref = np.einsum("eg,egki,kl,eglj->eij", det * w, b, np.linalg.inv(compliance), b, optimize=True)
    assert np.abs(ke - ref).max() < 1e-12 * np.abs(ref).max()


def test_free_free_has_exactly_six_rigid_modes(small_model):
    lam = sla.eigh(small_model.K.toarray(), small_model.M.toarray(), eigvals_only=True, subset_by_index=[0, 7])
    assert np.all(np.abs(lam[:6]) < 1e-9 * lam[6])
    assert lam[6] > 1.0  # first elastic eigenvalue, rad²/s²
    g = rigid_body_field(small_model.mesh.points, 3, (0.0, 0.0, 0.0))
    assert np.abs(small_model.K @ g).max() < 1e-12 * abs(small_model.K).max() * BODY.length


def test_rigid_mass_converges_to_exact():
    exact = BODY.rigid_mass_about((0.0, 0.0, 0.0))
    errors = []
    for nt in (8, 16):
        m = build_model(BODY, "solid", n_theta=nt, n_r=1, n_z=2)
        g = rigid_body_field(m.mesh.points, 3, (0.0, 0.0, 0.0))
        errors.append(np.abs(g.T @ (m.M @ g) - exact).max() / np.abs(exact).max())
    # quadratic arcs: the volume error falls as h⁴ (measured 8.5e-4 → 5.4e-5)
    assert errors[0] < 1e-3 and errors[1] < errors[0] / 12.0


def test_mass_and_inertia_match_trimesh():
    m = build_model(BODY, "solid", n_theta=32, n_r=1, n_z=2)
    g = rigid_body_field(m.mesh.points, 3, (0.0, 0.0, 0.0))
    fe = g.T @ (m.M @ g)
    tube = trimesh.creation.annulus(r_min=BODY.ri, r_max=BODY.ro, height=BODY.length, sections=2048)
    tube.apply_translation([0.0, 0.0, 0.5 * BODY.length - tube.bounds[:, 2].mean()])
    tube.density = BODY.density
    c = tube.center_mass
    inertia_o = tube.moment_inertia + tube.mass * (c @ c * np.eye(3) - np.outer(c, c))
    assert fe[0, 0] == pytest.approx(tube.mass, rel=1e-5)
    np.testing.assert_allclose(fe[3:, 3:], inertia_o, rtol=1e-5, atol=1e-5 * inertia_o.max())
    np.testing.assert_allclose(fe[:3, 3:], -tube.mass * skew(c), atol=1e-5 * tube.mass * BODY.length)


def test_patch_test_linear_field_exact():
    """Constant strain on a curved (non-affine) mesh: prescribing u = A x + c on the boundary
    reproduces it exactly at the interior nodes."""
    m = build_model(BODY, "solid", n_theta=6, n_r=2, n_z=2)
    p = m.mesh.points
    r = np.hypot(p[:, 0], p[:, 1])
    boundary = (np.abs(r - BODY.ri) < 1e-12) | (np.abs(r - BODY.ro) < 1e-12) | (p[:, 2] == 0) | (p[:, 2] == BODY.length)
    assert 0 < np.count_nonzero(~boundary)
    a = np.random.default_rng(1).normal(scale=1e-3, size=(3, 3))
    u = (p @ a.T + [1e-3, -2e-3, 3e-3]).ravel()
    bd = (np.flatnonzero(boundary)[:, None] * 3 + np.arange(3)).ravel()
    it = np.setdiff1d(np.arange(m.n_dof), bd)
    k = m.K.tocsr()
    u_i = np.linalg.solve(k[it][:, it].toarray(), -k[it][:, bd] @ u[bd])
    np.testing.assert_allclose(u_i, u[it], atol=1e-12)


def test_axial_rod_mode_with_lateral_inertia():
    """uz = 0 on the base only (radial and circumferential motion free): the first axial mode is
    the quarter-wave rod, lowered by lateral (Poisson) inertia; Love's rod theory,
    f = (k/2π) √(E/ρ) / √(1 + ν² k² J/A), k = π/2L, leaves ~0.1 % of higher-order effects."""
    m = build_model(BODY, "solid", n_theta=8, n_r=1, n_z=4)
    p = m.mesh.points
    free = np.setdiff1d(np.arange(m.n_dof), np.flatnonzero(p[:, 2] == 0.0) * 3 + 2)
    kf, mf = m.K[free][:, free].toarray(), m.M[free][:, free].toarray()
    lam, phi = sla.eigh(kf, mf, subset_by_index=[0, 15])
    assert np.sum(np.abs(lam) < 1e-6 * lam.max()) == 3  # tx, ty and rz stay free
    gz = rigid_body_field(p, 3, (0.0, 0.0, 0.0))[free, 2]
    pz = (phi.T @ (mf @ gz)) ** 2
    f = np.sqrt(lam[np.argmax(pz)]) / (2 * np.pi)
    k = np.pi / (2 * BODY.length)
    f_rod = k * np.sqrt(BODY.youngs_modulus / BODY.density) / (2 * np.pi)
    f_love = f_rod / np.sqrt(1 + BODY.poisson_ratio**2 * k**2 * BODY.polar_moment / BODY.area)
    assert f == pytest.approx(f_love, rel=3e-3)
    assert f < f_love < f_rod


def test_interpolation_between_levels_is_the_identity_on_the_nodes_and_close_on_smooth_fields():
    """fem.mesh.solid.interpolation: a mesh's own nodes get their own values, weights sum to one,
    and a quadratic field of x, y, z carried from the default to the fine level (both with patch
    breaks) errs by the elements' curvature alone (measured 1.7e-5 of its largest value)."""
    body = transmitter()
    breaks = {"z_breaks": (0.3, 2.1), "theta_breaks_deg": (40.0, 250.0)}
    source = make_mesh(body, **LEVELS["default"], **breaks)
    target = make_mesh(body, **LEVELS["fine"], **breaks)
    own = interpolation(source, source.points)
    assert abs(own - sp.identity(source.n_nodes)).max() < 1e-9
    w = interpolation(source, target.points)
    np.testing.assert_allclose(w.sum(axis=1), 1.0, rtol=1e-12)

    def field(p):
        return p[:, 0] ** 2 + 0.3 * p[:, 1] * p[:, 2] + p[:, 2] ** 2

    exact = field(target.points)
    assert np.abs(w @ field(source.points) - exact).max() < 1e-4 * np.abs(exact).max()
