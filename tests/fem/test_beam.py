"""3-D Timoshenko beam family: closed forms, the Timoshenko frequency equation, rigid-body
identities and input checks. DOF per node (tx, ty, tz, rx, ry, rz), SI units."""

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq

from fem.body import HollowCylinder, receiver, transmitter
from fem.element.timoshenko_beam import (
    DOFS_PER_NODE,
    bending_mass,
    bending_shape_functions,
    bending_stiffness,
    shear_coefficient,
    shear_parameter,
)
from fem.checks import self_checks
from fem.errors import FEInputError
from fem.mesh.beam import LEVELS, make_mesh
from fem.model import assemble_model, build_model, rigid_body_field
from fem.modes import cantilever_modes

N_MODES = 10


@pytest.fixture(scope="module")
def tx_model():
    return build_model(transmitter(), "beam")


@pytest.fixture(scope="module")
def tx_modes(tx_model):
    return cantilever_modes(tx_model, n_modes=N_MODES)


def clamped_frequencies(model, n_modes=N_MODES):
    """Our own clamp: drop the six DOF of the z = 0 node, dense generalized eigh (Hz)."""
    base = int(np.flatnonzero(model.mesh.points[:, 2] == 0.0)[0])
    keep = np.setdiff1d(np.arange(model.n_dof), base * DOFS_PER_NODE + np.arange(DOFS_PER_NODE))
    k, m = model.K.toarray()[np.ix_(keep, keep)], model.M.toarray()[np.ix_(keep, keep)]
    lam = sla.eigh(k, m, eigvals_only=True, subset_by_index=[0, n_modes - 1])
    return np.sqrt(lam) / (2.0 * np.pi)


def timoshenko_cantilever_bending_hz(body: HollowCylinder, n_roots: int = 1) -> np.ndarray:
    """Clamped-free bending frequencies (Hz) of the Timoshenko beam (shear + rotary inertia)
    below the shear cutoff ω_c = √(kGA/ρI), solved independently of the FE code.

    Timoshenko (1921) equations, general solution and clamped-free determinant as in
    T. C. Huang, "The effect of rotatory inertia and of shear deformation on the frequency and
    normal mode equations of uniform beams with simple end conditions", J. Appl. Mech. 28
    (1961) 579–584:  ρA ẅ = kGA (w'' − ψ'),  ρI ψ̈ = EI ψ'' + kGA (w' − ψ).
    With w ∝ e^{λx}: kGA·EI λ⁴ + ω²(kGA·ρI + ρA·EI) λ² + ρAω²(ρIω² − kGA) = 0, so below ω_c
    λ = ±α, ±iβ and ψ follows from kGA(λ²w − λψ) + ρAω² w = 0. The hyperbolic part is written
    as e^{−αx}, e^{−α(L−x)} so the 4 × 4 determinant (w = ψ = 0 at x = 0; EIψ' = 0 and
    kGA(w' − ψ) = 0 at x = L) stays well conditioned for slender and stubby beams alike.
    Roots by a scan for sign changes, then brentq."""
    e, g, rho = body.youngs_modulus, body.shear_modulus, body.density
    a, i, L = body.area, body.second_moment, body.length
    kga = shear_coefficient(body.poisson_ratio, body.ri / body.ro) * g * a

    def det(omega):
        w2 = omega**2
        s = rho * a * w2 / kga
        c4, c2, c0 = kga * e * i, w2 * (kga * rho * i + rho * a * e * i), rho * a * w2 * (rho * i * w2 - kga)
        root = np.sqrt(c2**2 - 4.0 * c4 * c0)
        al, be = np.sqrt((root - c2) / (2.0 * c4)), np.sqrt((root + c2) / (2.0 * c4))
        qa, qb = (al**2 + s) / al, (be**2 - s) / be  # ψ amplitude per unit w amplitude
        ea, cb, sb = np.exp(-al * L), np.cos(be * L), np.sin(be * L)
        # columns: w = e^{−αx}, e^{−α(L−x)}, cos βx, sin βx  with  ψ = −qa·, +qa·, −qb sin, +qb cos
        return np.linalg.det(np.array([
            [1.0, ea, 1.0, 0.0],                                   # w(0)
            [-qa, qa * ea, 0.0, qb],                               # ψ(0)
            [al * qa * ea, al * qa, -be * qb * cb, -be * qb * sb],  # ψ'(L)
            [ea / al, -1.0 / al, -sb / be, cb / be],               # (w' − ψ)(L) / s
        ]))

    w_eb = 1.875104**2 * np.sqrt(e * i / (rho * a * L**4))  # scan scale only
    w_cut = np.sqrt(kga / (rho * i))
    grid = np.linspace(0.05 * w_eb, min(40.0 * w_eb, 0.999 * w_cut), 4000)
    vals = np.array([det(w) for w in grid])
    brackets = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
    assert brackets.size >= n_roots, "fewer bending roots below the shear cutoff than requested"
    return np.array([brentq(det, grid[j], grid[j + 1], xtol=1e-14, rtol=1e-13)
                     for j in brackets[:n_roots]]) / (2.0 * np.pi)


def mode_frequency(modes, kind: str) -> float:
    return float(modes.frequencies_hz[modes.mode_types.index(kind)])


# --- mesh ---

def test_mesh_layout():
    body = transmitter()
    mesh = make_mesh(body, 4)
    assert mesh.cell_type == "line" and mesh.counts == {"n_elements": 4}
    assert mesh.cells.tolist() == [[0, 1], [1, 2], [2, 3], [3, 4]]
    np.testing.assert_allclose(mesh.points[:, 2], np.linspace(0.0, body.length, 5))
    assert not mesh.points[:, :2].any()
    assert set(LEVELS) == {"coarse", "default", "fine"}


@pytest.mark.parametrize("bad", [0, -1, 2.5, True])
def test_bad_n_elements_raises(bad):
    with pytest.raises(FEInputError, match="n_elements"):
        make_mesh(transmitter(), bad)


# --- element identities ---

def test_cowper_coefficient_limits():
    assert shear_coefficient(0.3, 0.0) == pytest.approx(6 * 1.3 / 8.8)  # solid circle 6(1+ν)/(7+6ν)
    assert shear_coefficient(0.3, 1.0) == pytest.approx(2 * 1.3 / 4.9)  # thin ring 2(1+ν)/(4+3ν)


def test_stiffness_is_energy_of_shape_functions():
    """Przemieniecki's closed form = ∫ EI θ'ᵀθ' + kGA γᵀγ over the Friedman–Kosmatka shapes
    (derivatives by complex step, 4-point Gauss is exact for these polynomials)."""
    body = transmitter()
    L = np.array([0.3, 1.0, 4.0])
    phi = shear_parameter(body, L)
    ei = body.youngs_modulus * body.second_moment
    kga = ei * 12.0 / (phi * L**2)
    g, w = np.polynomial.legendre.leggauss(4)
    xi, w = 0.5 * (g + 1.0), 0.5 * w
    h = 1e-30
    n_w, n_t = bending_shape_functions(xi[:, None] + 0j, L, phi)
    dw, dt = (np.imag(f) / (h * L[:, None]) for f in bending_shape_functions(xi[:, None] + 1j * h, L, phi))
    gamma = dw - n_t.real
    energy = L[:, None, None] * (ei * np.einsum("q,qei,qej->eij", w, dt, dt)
                                 + kga[:, None, None] * np.einsum("q,qei,qej->eij", w, gamma, gamma))
    np.testing.assert_allclose(energy, bending_stiffness(L, ei, phi), rtol=1e-10, atol=1e-12 * ei / L.min())
    np.testing.assert_allclose(gamma, np.broadcast_to(gamma[:1], gamma.shape), atol=1e-12 * np.abs(gamma).max())


def test_mass_reduces_to_euler_bernoulli_closed_form():
    """At Φ = 0 the mass is the cubic-Hermite one with rotary inertia (Przemieniecki 1968,
    ch. 11): ρAL/420·[[156, 22L, 54, −13L], …] + ρI/(30L)·[[36, 3L, −36, 3L], …]."""
    L, ra, ri = 1.7, 3.0, 0.4
    translational = ra * L / 420.0 * np.array([
        [156, 22 * L, 54, -13 * L], [22 * L, 4 * L**2, 13 * L, -3 * L**2],
        [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L**2, -22 * L, 4 * L**2]])
    rotary = ri / (30.0 * L) * np.array([
        [36, 3 * L, -36, 3 * L], [3 * L, 4 * L**2, -3 * L, -L**2],
        [-36, -3 * L, 36, -3 * L], [3 * L, -L**2, -3 * L, 4 * L**2]])
    np.testing.assert_allclose(bending_mass(np.array([L]), ra, ri, 0.0)[0], translational + rotary, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("n_elements", [1, 3])
def test_cantilever_tip_load_is_nodally_exact(n_elements):
    """Tip load P along x: δ = PL³/(3EI) + PL/(kGA), tip rotation ry = PL²/(2EI) (θ × z ⇒ +x)."""
    body = transmitter()
    model = build_model(body, "beam", n_elements=n_elements)
    free = np.arange(DOFS_PER_NODE, model.n_dof)
    f = np.zeros(model.n_dof)
    p = 1.0e3
    f[-6] = p
    u = np.zeros(model.n_dof)
    u[free] = np.linalg.solve(model.K.toarray()[np.ix_(free, free)], f[free])
    ei = body.youngs_modulus * body.second_moment
    kga = shear_coefficient(body.poisson_ratio, body.ri / body.ro) * body.shear_modulus * body.area
    L = body.length
    assert u[-6] == pytest.approx(p * L**3 / (3 * ei) + p * L / kga, rel=1e-10)
    assert u[-2] == pytest.approx(p * L**2 / (2 * ei), rel=1e-10)


def test_rigid_mass_is_exact(tx_model):
    g = rigid_body_field(tx_model.mesh.points, DOFS_PER_NODE, (0.0, 0.0, 0.0))
    exact = tx_model.body.rigid_mass_about((0.0, 0.0, 0.0))
    np.testing.assert_allclose(g.T @ (tx_model.M @ g), exact, rtol=1e-9, atol=1e-9 * np.abs(exact).max())


def free_free_eigenvalues(model):
    return sla.eigh(model.K.toarray(), model.M.toarray(), eigvals_only=True)


def test_free_free_has_six_rigid_modes():
    lam = free_free_eigenvalues(build_model(transmitter(), "beam", n_elements=10))
    assert np.all(np.abs(lam[:6]) < 1e-8 * lam[-1])
    assert lam[6] > 1e-6 * lam[-1]


def test_arbitrary_orientation_keeps_spectrum():
    """Rotating the mesh (axis along x, then a generic direction) leaves the spectrum unchanged."""
    body = transmitter()
    mesh = make_mesh(body, 6)
    ref = free_free_eigenvalues(assemble_model(body, mesh, "beam"))
    along_x = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # z → x
    generic = sla.expm(np.array([[0.0, -0.4, 0.7], [0.4, 0.0, -1.1], [-0.7, 1.1, 0.0]]))
    for q in (along_x, generic):
        turned = type(mesh)(mesh.points @ q.T, mesh.cells, mesh.cell_type, mesh.counts)
        lam = free_free_eigenvalues(assemble_model(body, turned, "beam"))
        np.testing.assert_allclose(lam[6:], ref[6:], rtol=1e-9)


# --- cantilever frequencies ---

def test_own_clamp_matches_cantilever_modes(tx_model, tx_modes):
    np.testing.assert_allclose(clamped_frequencies(tx_model), tx_modes.frequencies_hz, rtol=1e-8)


def test_torsion_and_axial_closed_forms(tx_modes):
    body = transmitter()
    f_t = np.sqrt(body.shear_modulus / body.density) / (4.0 * body.length)
    f_a = np.sqrt(body.youngs_modulus / body.density) / (4.0 * body.length)
    assert mode_frequency(tx_modes, "torsion") == pytest.approx(f_t, rel=1e-3)
    assert mode_frequency(tx_modes, "axial") == pytest.approx(f_a, rel=1e-3)


def test_frequency_equation_reduces_to_euler_bernoulli():
    body = HollowCylinder("slender", 0.010, 0.020, 20.0, 1.0e8, 0.3, 233.23)
    f_eb = 1.8751040687**2 / (2 * np.pi * body.length**2) * np.sqrt(
        body.youngs_modulus * body.second_moment / (body.density * body.area))
    assert timoshenko_cantilever_bending_hz(body)[0] == pytest.approx(f_eb, rel=1e-5)


def test_bending_matches_timoshenko_equation(tx_modes):
    f = timoshenko_cantilever_bending_hz(transmitter(), n_roots=2)
    bending = np.array([fk for fk, t in zip(tx_modes.frequencies_hz, tx_modes.mode_types) if t.startswith("bending")])
    np.testing.assert_allclose(bending[:2], [f[0], f[0]], rtol=1e-3)  # the first bending pair
    np.testing.assert_allclose(bending[2:4], [f[1], f[1]], rtol=1e-3)  # the second bending pair


def test_receiver_transmitter_ratio(tx_modes):
    rx = cantilever_modes(build_model(receiver(), "beam"), n_modes=N_MODES)
    np.testing.assert_allclose(rx.frequencies_hz / tx_modes.frequencies_hz,
                               np.sqrt(233.23 / 100.01), rtol=1e-6)


def test_pipeline_self_checks_pass(tx_modes):
    checks = self_checks(tx_modes)
    assert all(c["passed"] for c in checks.values()), checks
