"""fem.reduced: Rayleigh–Ritz on a basis of the coarse hex20 solid for elastic patches — exact for a
patch whose modes the basis holds, an upper bound of every full solve's frequency elsewhere, closer
near a held patch with the static responses to its parameter steps; the springs-free modes solve
the free body."""

import dataclasses

import numpy as np
import pytest

from fem.attachment import BaseRegion, ElasticPatch, SidePatch
from fem.body import preset
from fem.errors import FEInputError
from fem.model import build_model, rigid_body_field
from fem.modes import cantilever_modes
from fem.reduced import RitzBasis, spring_step_responses, springs_free_modes

N = 5
HELD = ElasticPatch(SidePatch(1.3, 1.4, 150.0), 1e7)  # z_c m, ℓ m, w deg; k N/m³
NEAR = ElasticPatch(SidePatch(1.32, 1.37, 153.0), 1.1e7)  # about 1 % of each range from HELD


@pytest.fixture(scope="module")
def model():
    return build_model(preset("transmitter"), "solid", "coarse")


@pytest.fixture(scope="module")
def held(model):
    return cantilever_modes(model, HELD, N, keep_factor=True)


@pytest.fixture(scope="module")
def free_modes(model):
    return springs_free_modes(model, 10)


@pytest.fixture(scope="module")
def basis(model, held, free_modes):
    return RitzBasis.build(model, [free_modes, held.phi_E], full_solves=2)


def test_basis_is_m_orthonormal_and_adds_only_what_it_lacks(model, basis, held):
    v = basis.V
    np.testing.assert_allclose(v.T @ (model.M @ v), np.eye(basis.size), atol=1e-10)
    np.testing.assert_allclose(basis.K_r, v.T @ (model.K @ v), rtol=1e-10, atol=1e-6 * np.abs(basis.K_r).max())
    assert basis.size == 6 + 10 + N
    # already held (or zero, as the response to a step that moves no spring): nothing added, the solve counted
    same = basis.enriched(np.hstack([held.phi_E, basis.G, np.zeros((model.n_dof, 1))]))
    assert same.size == basis.size and same.full_solves == basis.full_solves + 1 and np.isfinite(same.V).all()


def test_springs_free_modes_are_the_free_bodys_elastic_modes(model, free_modes):
    lam = np.einsum("ik,ik->k", free_modes, model.K @ free_modes)
    residual = model.K @ free_modes - (model.M @ free_modes) * lam
    assert np.linalg.norm(residual) <= 1e-6 * np.linalg.norm(model.K @ free_modes)
    g = rigid_body_field(model.mesh.points, model.dofs_per_node, (0.0, 0.0, 0.0))
    assert np.abs(g.T @ (model.M @ free_modes)).max() < 1e-8  # no rigid motion among them
    assert 20.0 < np.sqrt(lam[0]) / (2 * np.pi) < 50.0  # the first free-free bending pair, 32 Hz


def test_exact_for_a_patch_whose_modes_it_holds(basis, held):
    red = basis.modes(HELD, N)
    np.testing.assert_allclose(red.frequencies_hz, held.frequencies_hz, rtol=1e-9)
    np.testing.assert_allclose(red.M_AR, held.M_AR, rtol=1e-9, atol=1e-9 * np.abs(held.M_AR).max())
    np.testing.assert_allclose(np.abs(red.M_AE), np.abs(held.M_AE), atol=1e-7 * np.abs(held.M_AE).max())
    assert red.mode_types == held.mode_types


def test_ritz_frequencies_bound_the_full_solves_from_above(model, basis):
    """Courant–Fischer: every Ritz value is at or above the full solve's, at patches far from the
    held one as near it."""
    rng = np.random.default_rng(3)
    for _ in range(4):
        z_c, length, width, log_k = rng.uniform([0.5, 0.5, 40.0, 6.0], [3.5, 2.5, 300.0, 9.0])
        patch = ElasticPatch(SidePatch(z_c, length, width), 10.0 ** log_k)
        full = cantilever_modes(model, patch, N).frequencies_hz[:N]
        red = basis.modes(patch, N).frequencies_hz
        assert np.all(red >= full * (1.0 - 1e-12)), (patch, red / full - 1)


def test_step_responses_make_a_nearby_patch_much_closer(model, basis, held):
    full = cantilever_modes(model, NEAR, N).frequencies_hz[:N]
    plain = basis.modes(NEAR, N).frequencies_hz / full - 1.0
    richer = basis.enriched(spring_step_responses(held, [(HELD, NEAR)]), 0).modes(NEAR, N).frequencies_hz / full - 1.0
    assert np.all(plain >= -1e-12) and np.all(richer >= -1e-12)  # both upper bounds
    assert richer.max() < 0.05 * plain.max(), (plain, richer)  # measured 0.007


def test_bad_inputs_name_the_field(basis, held):
    with pytest.raises(FEInputError, match="region"):
        basis.modes(BaseRegion(), N)
    with pytest.raises(FEInputError, match="n_modes"):
        basis.modes(HELD, basis.size + 1)
    with pytest.raises(FEInputError, match="keep_factor"):
        spring_step_responses(dataclasses.replace(held, factor=None), [(HELD, NEAR)])
