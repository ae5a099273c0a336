"""9-node MITC9 Reissner–Mindlin shell (fem.mesh.shell + fem.element.mindlin_shell).

Checks: mesh geometry; exactly six zero-energy modes (one element and a free tube, drilling
included); the rigid mass GᵀMG against the exact annulus, converging at the quadratic rate;
the base-clamped transmitter against closed forms, converging under refinement, free of the
membrane locking the displacement-based element shows; bad input → FEInputError.
"""

import numpy as np
import pytest
import scipy.linalg as sla
from threadpoolctl import threadpool_limits

from fem.body import transmitter
from fem.element import mindlin_shell
from fem.errors import FEInputError
from fem.mesh import Mesh
from fem.mesh.node_order import QUAD9_NATURAL_COORDS
from fem.mesh.shell import LEVELS, make_mesh
from fem.model import FEModel, assemble_model, build_model, rigid_body_field
from fem.modes import cantilever_modes

BODY = transmitter()
# A generalized eigenvalue ω² counts as zero when |ω²| ≤ ZERO_RTOL · max ω² (round-off of the
# dense solve is ~1e-16 relative); the first flexible one must exceed FLEX_RTOL · max ω².
ZERO_RTOL = 1e-10
FLEX_RTOL = 1e-5


def shell_model(n_theta, n_z) -> FEModel:
    return build_model(BODY, "shell", n_theta=n_theta, n_z=n_z)


def displacement_based_model(n_theta, n_z) -> FEModel:
    """The same shell without the MITC9 assumed strains (the locking reference)."""
    return assemble_model(BODY, make_mesh(BODY, n_theta, n_z), "shell", assumed_strain=False)


def zero_and_flexible(k, m):
    """Number of zero eigenvalues of K φ = ω² M φ and the 7th relative to the largest."""
    with threadpool_limits(limits=1, user_api="blas"):  # small dense solve: threads only contend
        lam = sla.eigh(k, m, eigvals_only=True)
    scale = np.abs(lam).max()
    return int(np.sum(np.abs(lam) <= ZERO_RTOL * scale)), lam[6] / scale


@pytest.fixture(scope="module")
def clamped():
    """Base-clamped transmitter cantilever modes (first 10) on a mesh ladder, MITC9 and plain."""
    out = {(nt, nz, True): cantilever_modes(shell_model(nt, nz), n_modes=10) for nt, nz in
           [(8, 4), (12, 6), (16, 8), (32, 16)]}
    out[(16, 8, False)] = cantilever_modes(displacement_based_model(16, 8), n_modes=10)
    return out


def test_mesh_nodes_on_the_arc_closed_around_theta():
    mesh = make_mesh(BODY, 6, 3)
    r = np.hypot(mesh.points[:, 0], mesh.points[:, 1])
    assert np.allclose(r, BODY.mid_radius, rtol=0, atol=1e-12)
    assert mesh.n_nodes == 12 * 7 == np.unique(mesh.points.round(9), axis=0).shape[0]
    assert mesh.cells.shape == (18, 9) and mesh.cell_type == "quad9" and mesh.counts == {"n_theta": 6, "n_z": 3}
    assert np.bincount(mesh.cells.ravel()).min() >= 1  # every node used, the seam shared
    theta = np.unwrap(np.arctan2(mesh.points[mesh.cells, 1], mesh.points[mesh.cells, 0]), axis=1)
    # mid-side nodes at the half angle of their corners (on the arc, not the chord)
    assert np.allclose(theta[:, 4], 0.5 * (theta[:, 0] + theta[:, 1]))
    assert np.allclose(theta[:, 8], theta[:, 4])
    assert np.isclose(mesh.points[:, 2].max(), BODY.length) and mesh.points[:, 2].min() == 0.0
    assert all(set(LEVELS[k]) == {"n_theta", "n_z"} for k in ("coarse", "default", "fine"))


def test_directors_are_the_outward_radial_normals():
    mesh = make_mesh(BODY, 5, 2)
    radial = mesh.points * [1, 1, 0] / BODY.mid_radius
    assert np.allclose(mindlin_shell.nodal_directors(mesh), radial, atol=1e-12)


@pytest.mark.parametrize("assumed_strain", [True, False])
def test_single_element_has_exactly_six_zero_energy_modes(assumed_strain):
    """One curved 120° element and one flat element: no spurious mechanism, drilling included."""
    tube = make_mesh(BODY, 3, 1)
    nodes, local = np.unique(tube.cells[:1], return_inverse=True)
    curved = Mesh(tube.points[nodes], local.reshape(1, 9), "quad9")
    flat = Mesh(np.column_stack([0.3 * QUAD9_NATURAL_COORDS, np.zeros(9)]), np.arange(9)[None], "quad9")
    for mesh in (curved, flat):
        ke, me = mindlin_shell.element_matrices(mesh, BODY, assumed_strain=assumed_strain)
        n_zero, flexible = zero_and_flexible(ke[0], me[0])
        assert n_zero == 6
        assert flexible > FLEX_RTOL


def test_free_tube_has_exactly_six_zero_energy_modes_and_rigid_motions_strain_free():
    m = shell_model(4, 2)
    k = m.K.toarray()
    n_zero, flexible = zero_and_flexible(k, m.M.toarray())
    assert n_zero == 6
    assert flexible > FLEX_RTOL
    g = rigid_body_field(m.mesh.points, 6, (0.3, -0.2, 1.0))
    assert np.abs(k @ g).max() <= 1e-12 * np.abs(k).max() * np.abs(g).max()


def test_rigid_mass_matches_the_annulus_and_converges():
    """GᵀMG vs the exact 6 × 6 rigid mass: the error is the quadratic arc interpolation, O(h⁴)
    (measured 7.8e-4 at 8 elements around, 4.9e-5 at 16), plus the drilling rotary mass
    (~1e-5 relative on rx, ry)."""
    exact = BODY.rigid_mass_about((0.0, 0.0, 0.0))
    errs, volume = [], []
    for nt in (8, 16):
        m = shell_model(nt, 2)
        g = rigid_body_field(m.mesh.points, 6, (0.0, 0.0, 0.0))
        rigid = g.T @ (m.M @ g)
        assert np.allclose(rigid, rigid.T, rtol=0, atol=1e-9 * np.abs(exact).max())
        errs.append(np.abs(rigid - exact).max() / np.abs(exact).max())
        volume.append(abs(rigid[0, 0] / BODY.density / (BODY.area * BODY.length) - 1))
    assert errs[0] < 2e-3 and errs[1] < 2e-4
    assert volume[1] < 1e-4
    assert errs[0] / errs[1] > 12 and volume[0] / volume[1] > 12  # ~16 for O(h⁴)


def test_clamped_tube_spectrum_against_closed_forms(clamped):
    """Default mesh (16 × 8). Closed forms for the clamped-free tube: torsion (1/4L)√(G/ρ) (exact
    for a circular tube; the 3-D Jacobian makes the shell reproduce it), axial rod (1/4L)√(E/ρ)
    (the shell's Poisson/radial-inertia coupling moves it by a few tenths of a percent),
    Euler–Bernoulli bending 1.8751²/(2π L²) √(EI/ρA), an upper bound that transverse shear
    lowers by about a quarter for this stubby tube (L/D = 1.7)."""
    res = clamped[(16, 8, True)]
    f, types = res.frequencies_hz, res.mode_types
    length, rho = BODY.length, BODY.density
    torsion = np.sqrt(BODY.shear_modulus / rho) / (4 * length)
    axial = np.sqrt(BODY.youngs_modulus / rho) / (4 * length)
    euler = 1.8751**2 / (2 * np.pi * length**2) * np.sqrt(BODY.youngs_modulus * BODY.second_moment / (rho * BODY.area))
    assert types[:3] == ("bending_t1", "bending_t2", "torsion")
    assert types[3:5] == ("shell", "shell") and types[7] == "axial"
    assert np.isclose(f[0], f[1], rtol=1e-6)
    assert 0.7 * euler < f[0] < 0.8 * euler
    assert f[2] == pytest.approx(torsion, rel=1e-4)
    assert f[7] == pytest.approx(axial, rel=1e-2)


def test_clamped_frequencies_converge_and_agree_with_finer_mesh(clamped):
    """MITC9 frequencies decrease monotonically under refinement, the corrections shrink faster
    than the O(h²) rate, and the default mesh is within 0.3 % of the fine one (LEVELS)."""
    f = np.array([clamped[(nt, nz, True)].frequencies_hz for nt, nz in [(8, 4), (12, 6), (16, 8), (32, 16)]])
    steps = np.diff(f, axis=0)
    assert np.all(steps[:, 3:5] < 0) and np.all(steps[:, 8:] < 0)  # ovalling pairs from above
    oval = steps[:2, 3]
    assert oval[0] / oval[1] > (8**-2 - 12**-2) / (12**-2 - 16**-2)
    assert np.max(np.abs(f[2] / f[3] - 1)) < 3e-3


def test_mitc9_removes_membrane_locking(clamped):
    """The plain displacement-based element (full 3 × 3) is 0.66 % stiff on the inextensional
    ovalling pair at 16 × 8; MITC9 on the same mesh is within 0.15 % of the 32 × 16 reference, and
    both agree on the bending and torsion modes, which are not locking-sensitive."""
    ref = clamped[(32, 16, True)].frequencies_hz
    mitc = clamped[(16, 8, True)].frequencies_hz / ref - 1
    plain = clamped[(16, 8, False)].frequencies_hz / ref - 1
    assert plain[3] > 5e-3
    assert np.max(np.abs(mitc)) < 1.5e-3
    assert np.abs(plain[3]) > 4 * np.abs(mitc[3])
    assert np.max(np.abs(plain[:3])) < 1e-3


@pytest.mark.parametrize("counts, name", [
    ({"n_theta": 2, "n_z": 2}, "n_theta"),
    ({"n_theta": 4.0, "n_z": 2}, "n_theta"),
    ({"n_theta": True, "n_z": 2}, "n_theta"),
    ({"n_theta": 8, "n_z": 0}, "n_z"),
    ({"n_theta": 8, "n_z": "3"}, "n_z"),
])
def test_bad_mesh_counts_raise(counts, name):
    with pytest.raises(FEInputError, match=name):
        make_mesh(BODY, **counts)
    with pytest.raises(FEInputError, match=name):
        build_model(BODY, "shell", **counts)


@pytest.mark.parametrize("options, name", [
    ({"n_thickness": 1}, "n_thickness"),
    ({"n_thickness": 2.5}, "n_thickness"),
    ({"drilling_factor": 0.0}, "drilling_factor"),
    ({"drilling_factor": "1e-3"}, "drilling_factor"),
])
def test_bad_element_options_raise(options, name):
    with pytest.raises(FEInputError, match=name):
        mindlin_shell.element_matrices(make_mesh(BODY, 3, 1), BODY, **options)


def test_wrong_cell_type_raises():
    mesh = make_mesh(BODY, 3, 1)
    with pytest.raises(FEInputError, match="cell_type"):
        mindlin_shell.element_matrices(Mesh(mesh.points, mesh.cells[:, :8], "quad8"), BODY)
