"""Rigid-body math shared by fem and brm_dyn (brm_kernel/rigid_body.py) against first principles."""

import numpy as np

import brm_kernel.rigid_body as rb


def test_skew_is_the_cross_product():
    rng = np.random.default_rng(1)
    r, v = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    np.testing.assert_allclose(np.einsum("nij,nj->ni", rb.skew(r), v), np.cross(r, v), rtol=1e-15)


def test_rigid_mass_matrix_is_the_sum_over_point_masses():
    """M = Σ m_i G_iᵀ G_i with G_i = [1, −S(x_i − A)], against the formula from m, c and I_cm."""
    rng = np.random.default_rng(2)
    x, m = rng.normal(size=(7, 3)), rng.uniform(0.5, 2.0, size=7)
    a = np.array([0.3, -0.2, 0.5])
    g = np.concatenate([np.broadcast_to(np.eye(3), (7, 3, 3)), -rb.skew(x - a)], axis=2)
    direct = np.einsum("n,nki,nkj->ij", m, g, g)
    cm = m @ x / m.sum()
    i_cm = sum(rb.parallel_axis(mi, xi - cm) for mi, xi in zip(m, x))
    np.testing.assert_allclose(rb.rigid_mass_matrix(m.sum(), cm - a, i_cm), direct, rtol=1e-12, atol=1e-12)


def test_hollow_cylinder_inertia_by_quadrature():
    ri, ro, length, mass = 0.7865, 1.18, 4.0, 2267.6
    r, dr = np.linspace(ri, ro, 401, retstep=True)
    z, dz = np.linspace(-length / 2, length / 2, 401, retstep=True)
    w_r = np.full(r.size, dr); w_r[[0, -1]] *= 0.5  # trapezoid weights
    w_z = np.full(z.size, dz); w_z[[0, -1]] *= 0.5
    rho = mass / (np.pi * (ro**2 - ri**2) * length)
    # ∫ρ (y² + z²) dV over the azimuth: π r² + 2π z², times r dr dz
    rr, zz = np.meshgrid(r, z, indexing="ij")
    wgt = np.outer(w_r, w_z) * rr * rho
    ixx = np.sum(wgt * (np.pi * rr**2 + 2 * np.pi * zz**2))
    izz = np.sum(wgt * 2 * np.pi * rr**2)
    np.testing.assert_allclose(rb.hollow_cylinder_inertia(mass, ri, ro, length).diagonal(), [ixx, ixx, izz],
                               rtol=1e-5)
