"""Eq 11–13 identities of the cantilever solution, independent of the element family."""

import numpy as np
import pytest
import scipy.linalg as sla

from fem.attachment import BaseRegion, SidePatch
from fem.body import receiver, transmitter
from fem.checks import self_checks
from fem.errors import FEInputError
from fem.modal_export import as_modal_set
from fem.model import build_model
from fem.modes import ModeSeed, cantilever_modes


@pytest.fixture(scope="module")
def beam_small():
    return build_model(transmitter(), "beam", n_elements=6)


def test_sum_rule_all_modes(beam_small):
    """Σ_k M_AE,kᵀ M_AE,k = M_AR − (M_AA − M_AI M_II⁻¹ M_IA) with the complete modal basis."""
    n_free = beam_small.n_dof - 6
    res = cantilever_modes(beam_small, n_modes=n_free, dense=True)
    p = res.part
    lhs = res.M_AE.T @ res.M_AE
    rhs = res.M_AR - (p.M_AA - p.M_IA.T @ sla.solve(p.M_II.toarray(), p.M_IA))
    assert np.linalg.norm(lhs - rhs) / np.linalg.norm(rhs) < 1e-8


def test_lanczos_matches_dense(beam_small):
    dense = cantilever_modes(beam_small, n_modes=8, dense=True)
    sparse = cantilever_modes(beam_small, n_modes=8)
    assert np.allclose(sparse.frequencies_hz, dense.frequencies_hz, rtol=1e-10)
    # the orientation/sign rule makes the shapes themselves repeatable, not only the frequencies
    assert np.allclose(np.abs(sparse.M_AE), np.abs(dense.M_AE), rtol=1e-6, atol=1e-8 * np.abs(dense.M_AE).max())


def test_self_checks_pass_and_could_fail(beam_small):
    res = cantilever_modes(beam_small, n_modes=6)
    checks = self_checks(res)
    assert all(c["passed"] for c in checks.values()), checks
    # a wrong point A moves the exact rigid mass, so the geometry check must catch a mix-up
    shifted = build_model(transmitter(), "beam", n_elements=6)
    wrong = cantilever_modes(shifted, n_modes=6, point=(0.0, 0.0, 0.0))
    exact_elsewhere = shifted.body.rigid_mass_about((0.0, 0.0, 1.0))
    assert np.linalg.norm(wrong.M_AR - exact_elsewhere) / np.linalg.norm(exact_elsewhere) > 1e-2


def test_pairs_oriented_and_typed():
    res = cantilever_modes(build_model(transmitter(), "beam", n_elements=20), n_modes=6)
    assert res.mode_types[:3] == ("bending_t1", "bending_t2", "torsion")
    # bending about t1 deflects along t2: no tx coupling, a ty and an rx coupling
    assert abs(res.M_AE[0, 0]) < 1e-9 * np.abs(res.M_AE[0]).max()
    assert abs(res.M_AE[0, 1]) > 0 and abs(res.M_AE[0, 3]) > 0


@pytest.mark.parametrize("dense", [False, True])
def test_pair_cut_by_n_modes_is_solved_and_oriented_whole(dense):
    """n_modes = 1 cuts the first bending pair: its partner is solved too, so the one mode
    returned is the same oriented mode (bending about t1) as in a solve that holds the pair."""
    model = build_model(transmitter(), "beam", n_elements=20)
    one = cantilever_modes(model, n_modes=1, dense=dense)
    six = cantilever_modes(model, n_modes=6, dense=dense)
    assert one.n_modes == 1 and one.mode_types == ("bending_t1",)
    assert np.allclose(one.phi_E[:, 0], six.phi_E[:, 0], rtol=0, atol=1e-7 * np.abs(six.phi_E[:, 0]).max())
    assert np.allclose(one.M_AE, six.M_AE[:1], rtol=0, atol=1e-7 * np.abs(six.M_AE[0]).max())


def test_leading_modes_of_a_larger_solve_are_the_smaller_solve_and_a_kept_factor_is_reused():
    """The main job's modal sets are the first n modes of the truth's 2n-mode solve: they must be
    what an n-mode solve returns (a pair cut at n oriented whole); and a kept factor handed back
    gives the same modes as factorizing again."""
    model = build_model(transmitter(), "beam", n_elements=20)
    five, twelve = cantilever_modes(model, n_modes=5), cantilever_modes(model, n_modes=12, keep_factor=True)
    cut = twelve.leading(5)
    assert cut.n_modes == 5 and cut.mode_types == five.mode_types and cut.phi_R is twelve.phi_R
    np.testing.assert_allclose(cut.omega2, five.omega2, rtol=1e-12)
    np.testing.assert_allclose(cut.phi_E, five.phi_E, rtol=0, atol=1e-9 * np.abs(five.phi_E).max())
    np.testing.assert_allclose(cut.M_AE, five.M_AE, rtol=0, atol=1e-9 * np.abs(five.M_AE).max())
    with pytest.raises(FEInputError, match="n_modes"):
        twelve.leading(13)
    again = cantilever_modes(model, n_modes=12, factor=twelve.factor)
    np.testing.assert_array_equal(again.omega2, twelve.omega2)
    np.testing.assert_array_equal(again.phi_E, twelve.phi_E)


def test_a_clamp_solved_with_the_free_bodys_ordering_restricted_is_the_same_clamp():
    """cantilever_modes with a fill ordering of the whole K (restricted to the interior DOF) gives
    the clamp it gives with K_II's own ordering, to round-off."""
    from fem.solver import fill_ordering, restricted_ordering

    model = build_model(transmitter(), "solid", "coarse")
    own = cantilever_modes(model, BaseRegion(), 5)
    ordering = fill_ordering(model.K, "superlu-nd", model.dofs_per_node)
    shared = cantilever_modes(model, BaseRegion(), 5, ordering=ordering)
    np.testing.assert_allclose(shared.omega2, own.omega2, rtol=1e-10)
    np.testing.assert_allclose(shared.M_AE, own.M_AE, rtol=0, atol=1e-8 * np.abs(own.M_AE).max())
    kept = np.array([0, 2, 3, 5])
    assert restricted_ordering(("superlu-nd", np.array([5, 1, 3, 0, 4, 2])), kept)[1].tolist() == [3, 2, 0, 1]


def test_a_looser_lanczos_tolerance_keeps_the_frequencies_and_couplings():
    """tol_factor = 1e4 (the attachment fit's table solves) stops block Lanczos earlier; the
    frequencies stay within 1e-12 and M_AE within 1e-8 of the tight solve's (second and first
    order in the residual)."""
    model = build_model(transmitter(), "solid", "coarse")
    tight = cantilever_modes(model, SidePatch(2.0, 1.0, 90.0), 5)
    loose = cantilever_modes(model, SidePatch(2.0, 1.0, 90.0), 5, tol_factor=1e4)
    np.testing.assert_allclose(loose.omega2, tight.omega2, rtol=1e-12)
    np.testing.assert_allclose(np.abs(loose.M_AE), np.abs(tight.M_AE), rtol=0, atol=1e-8 * np.abs(tight.M_AE).max())
    assert loose.mode_types == tight.mode_types


@pytest.mark.parametrize("method", ["superlu-nd", "pardiso", "pardiso-mixed"])
def test_a_start_from_another_mesh_gives_the_same_modes_in_fewer_block_steps(method, monkeypatch):
    """The coarse mesh's modes interpolated to the default mesh (ModeSeed) as block Lanczos's
    start, on the LU path (S = K⁻¹M), the Cholesky one (C, the start mapped to Lᵀ P φ) and the
    mixed-precision one (its single-precision Lanczos started the same way): the same stop
    test, so the same modes to round-off, in fewer block steps."""
    import fem.solver

    if method not in fem.solver.available_methods():
        pytest.skip(f"{method} not installed")
    steps, block_lanczos = [], fem.solver._block_lanczos

    def counted(apply, *args, **kw):
        steps.append(0)

        def counted_apply(x):
            steps[-1] += 1
            return apply(x)
        return block_lanczos(counted_apply, *args, **kw)

    monkeypatch.setattr(fem.solver, "_block_lanczos", counted)
    body, region = transmitter(), SidePatch(2.0, 1.0, 90.0)
    seed = ModeSeed.of(cantilever_modes(build_model(body, "solid", "coarse"), region, 6, factor_method=method))
    model = build_model(body, "solid", "default")
    random = cantilever_modes(model, region, 5, factor_method=method)
    started = cantilever_modes(model, region, 5, factor_method=method, start=seed.on(model.mesh))
    assert steps[2] < steps[1], steps
    np.testing.assert_allclose(started.omega2, random.omega2, rtol=1e-12)
    np.testing.assert_allclose(started.M_AE, random.M_AE, rtol=0, atol=1e-8 * np.abs(random.M_AE).max())
    assert started.mode_types == random.mode_types


def test_modal_set_fields(beam_small):
    ms = as_modal_set(cantilever_modes(beam_small, n_modes=5))
    assert ms.name == "transmitter.beam" and ms.M_AE.shape == (5, 6) and ms.M_AR.shape == (6, 6)
    assert ms.shapes.phi_E.shape == (5, beam_small.mesh.n_nodes, 6)
    assert np.allclose(ms.generalized_mass, 1.0, rtol=1e-12)
    assert np.all(ms.effective_mass_fraction["cumulative"][-1] <= 1.0 + 1e-12)
    # Φ_R at the nodes is the rigid motion about A: unit rz rotates node x into +y
    assert np.allclose(ms.shapes.phi_R[5, :, 5], 1.0)


@pytest.mark.parametrize("n_modes, match", [(0, "n_modes"), (101, "n_modes"), (2.5, "n_modes")])
def test_bad_n_modes(beam_small, n_modes, match):
    with pytest.raises(FEInputError, match=match):
        cantilever_modes(beam_small, n_modes=n_modes)


def test_n_modes_not_below_free_dofs():
    tiny = build_model(transmitter(), "beam", n_elements=1)
    with pytest.raises(FEInputError, match="free DOFs"):
        cantilever_modes(tiny, n_modes=6)


def test_region_catching_no_node(beam_small):
    with pytest.raises(FEInputError, match="catches no node"):
        cantilever_modes(beam_small, region=SidePatch(z_centre=10.0, z_length=0.5, angular_width_deg=30.0))
    with pytest.raises(FEInputError, match="z_length"):
        SidePatch(z_centre=1.0, z_length=-1.0, angular_width_deg=30.0)


def test_receiver_ratio(beam_small):
    t = cantilever_modes(beam_small, n_modes=5)
    r = cantilever_modes(build_model(receiver(), "beam", n_elements=6), n_modes=5)
    assert np.allclose(r.frequencies_hz / t.frequencies_hz, np.sqrt(233.23 / 100.01), rtol=1e-6)


def test_base_region_default_is_base():
    assert BaseRegion().describe()["kind"] == "base"


def test_explicit_counts_override_the_level_and_unknown_keys_refused():
    from fem.model import build_mesh

    mesh = build_mesh(transmitter(), "solid", "coarse", n_theta=8)
    assert mesh.counts["n_theta"] == 8 and mesh.counts["n_z"] == 6
    with pytest.raises(FEInputError, match="mesh count"):
        build_mesh(transmitter(), "beam", "coarse", n_theta=8)
