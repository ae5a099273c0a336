"""brm_dyn.control.frf against pyyeti's own frequency-response routines on the same matrices: the
spacecraft's θ/u, η/u against ``ode.FreqDirect`` on linear's second-order (M, D, K), and each
body's apparent mass at A against ``cb.cbtf`` on its Craig–Bampton pair (unit base
acceleration per DOF), both to 1e-8; the limits: M_app → M_AR as ω → 0, peaks at the cantilever ω."""


import numpy as np
import pytest

from brm_dyn.errors import ControlInputError
from brm_dyn.control.frf import apparent_mass, plant_response
from brm_dyn.control.linear import _second_order
from brm_dyn.plant import fe_plant, thesis_preset_plant
from modal_data.formats.craig_bampton import craig_bampton
from tests.fixtures.modal_sets import build_fe_set
from tests.fixtures.extras import needs_pyyeti

W = np.geomspace(0.3, 800.0, 500)


@pytest.fixture(scope="module")
def preset():
    return thesis_preset_plant()


@pytest.fixture(scope="module")
def truss_plant(truss_sets, truss_layout):
    return fe_plant(truss_sets, truss_layout, n_modes=3)


@pytest.fixture(scope="module")
def fe_set():
    return build_fe_set(n_modes=4)


@needs_pyyeti
@pytest.mark.parametrize("plant_name, alpha", [("preset", 0.0), ("truss_plant", 0.7)])
def test_plant_response_equals_pyyeti_freqdirect(plant_name, alpha, request):
    from modal_data.formats._pyyeti import pyyeti_module
    plant = request.getfixturevalue(plant_name)
    zeta = np.linspace(0.003, 0.03, plant.n_tau + plant.n_rho)
    r = plant_response(plant, W, alpha, zeta)
    M, D, K, _ = _second_order(plant, alpha, zeta)
    solver = pyyeti_module("ode").FreqDirect(M, D, K)
    for j in range(3):
        force = np.zeros((M.shape[0], W.size))
        force[j] = 1.0
        theirs = solver.fsolve(force, W / (2 * np.pi)).d
        ours = np.concatenate([r.theta[:, :, j], r.eta[:, :, j]], axis=1).T
        np.testing.assert_allclose(ours, theirs, rtol=1e-8, atol=1e-8 * np.abs(theirs).max())
    assert r.theta.shape == (W.size, 3, 3) and r.eta.shape == (W.size, plant.n_tau + plant.n_rho, 3)


@needs_pyyeti
def test_apparent_mass_equals_pyyeti_cbtf(fe_set):
    from modal_data.formats._pyyeti import pyyeti_module
    zeta = 0.02
    cb = craig_bampton(fe_set, zeta)
    ours = apparent_mass(fe_set, W, zeta)
    cbtf = pyyeti_module("cb").cbtf
    for j in range(6):
        a = np.zeros(6)
        a[j] = 1.0
        theirs = cbtf(cb.mass, cb.damping, cb.stiffness, a, W / (2 * np.pi), np.arange(6)).frc
        np.testing.assert_allclose(ours[:, :, j].T, theirs, rtol=1e-8, atol=1e-8 * np.abs(theirs).max())


def test_apparent_mass_limits(fe_set):
    low = apparent_mass(fe_set, [1e-6 * fe_set.omega_rad_s[0]], 0.01)[0]
    np.testing.assert_allclose(low.real, fe_set.M_AR, rtol=0, atol=1e-9 * np.abs(fe_set.M_AR).max())
    # mode 1 alone at Ω_1: M_AR + M_AE₁ᵀ M_AE₁ / (2jζ), the resonance a base-shake test shows
    peak = apparent_mass(fe_set, fe_set.omega_rad_s[:1], 0.01, n_modes=1)[0]
    term = np.outer(fe_set.M_AE[0], fe_set.M_AE[0]) / (2j * 0.01)
    np.testing.assert_allclose(peak, fe_set.M_AR + term, rtol=1e-12, atol=1e-12 * np.abs(term).max())


def test_bad_frequencies_are_refused(preset):
    with pytest.raises(ControlInputError, match="omega_rad_s"):
        plant_response(preset, [0.0, 1.0])
