"""fem.assembled: placed bodies joined at one free reference node, solved free-free.

Identities that could fail: the six rigid motions of the placed assembly (global components)
carry no strain energy (wrong turns of K or of the rotation DOF break it), exactly six roots
at ≈ 0 Hz, invariance of the roots under a rotation of the whole spacecraft, the rigid mass
by the parallel-axis theorem, and the embedded cantilever modes' mass normalization. The solve
through the reference node (InteriorFactors) against the whole-model factorization: the same
roots and mode spaces at every gimbal angle from one interior factor per body, and its block
factor against K − σM itself. The Rayleigh–Ritz solve on the bodies' interior bases against the
whole-model Lanczos: the same roots to 1e-8 and mode spaces at five gimbal angles from one basis
per body, every root inside its certified bound (also for a one-block basis, whose errors are
large), the Lanczos fallback where the cantilever modes given do not reach the roots wanted.
"""

import numpy as np
import pytest

from fem.assembled import (N_RIGID, RIGID_ROOT_TOL_HZ, RITZ_RTOL, InteriorFactors, Placement, _certified_ritz_pairs,
                           _eliminated_factor, _elimination, assemble_bodies, free_free_modes, free_free_ritz_modes)
from fem.body import receiver, transmitter
from fem.errors import FEInputError
from fem.model import build_model
from fem.modes import cantilever_modes
from fem.solver import available_methods
from modal_data import degenerate_groups
from brm_kernel.rigid_body import skew


def _rot(axis, angle):
    """Rodrigues: rotation by ``angle`` (rad) about unit ``axis``."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    s = skew(k)
    return np.eye(3) + np.sin(angle) * s + (1.0 - np.cos(angle)) * s @ s


TILT = _rot([0.3, -0.5, 0.8], 0.7)


@pytest.fixture(scope="module", params=["solid", "beam"])
def pair(request):
    """Transmitter and receiver, tiny meshes of the family, the receiver tilted and shifted."""
    counts = {"solid": {"n_theta": 6, "n_r": 1, "n_z": 2}, "beam": {"n_elements": 4}}[request.param]
    models = [build_model(transmitter(), request.param, **counts), build_model(receiver(), request.param, **counts)]
    return [Placement(models[0], np.eye(3), [-0.9, 0.0, -2.0]),
            Placement(models[1], TILT, TILT @ [2.1, 0.0, -2.0])]


def test_rigid_motions_carry_no_strain_energy(pair):
    am = assemble_bodies(pair)
    g = am.rigid_modes()
    kg = am.K @ g
    assert np.abs(kg).max() < 1e-9 * abs(am.K).max() * np.abs(g).max()
    # the check could fail: the unturned receiver (its K in body components) is strained
    wrong = assemble_bodies([pair[0], Placement(pair[1].model, np.eye(3), pair[1].translation)])
    assert np.abs(am.K @ wrong.rigid_modes()).max() > 1e-3 * abs(am.K).max()


def test_exactly_six_rigid_roots(pair):
    ff = free_free_modes(assemble_bodies(pair), 8)
    f = ff.frequencies_hz
    assert np.sum(np.abs(f) < RIGID_ROOT_TOL_HZ) == N_RIGID
    assert f[N_RIGID] > 1.0 and all(c["passed"] for c in ff.checks().values())
    gram = ff.modes.T @ (ff.assembled.M @ ff.modes)
    assert np.abs(gram - np.eye(gram.shape[0])).max() < 1e-10


def test_roots_invariant_under_a_rotation_of_the_whole_spacecraft(pair):
    q, p = _rot([1.0, 2.0, -0.5], 1.1), np.array([0.3, -0.2, 0.1])
    turned = [Placement(pl.model, q @ pl.rotation, q @ pl.translation + p) for pl in pair]
    a = free_free_modes(assemble_bodies(pair), 10, dense=True).elastic_frequencies_hz
    b = free_free_modes(assemble_bodies(turned, reference_point=p), 10, dense=True).elastic_frequencies_hz
    np.testing.assert_allclose(a, b, rtol=1e-9)


def test_rigid_mass_is_the_sum_about_the_reference_point(pair):
    """Each body's FE rigid mass about its own base centre (Eq 13 M_AR), turned and moved to
    the reference point by the parallel-axis theorem, sums to the assembly's Gᵀ M G."""
    am = assemble_bodies(pair)
    total = np.zeros((6, 6))
    for pl in pair:
        m_ar = cantilever_modes(pl.model, n_modes=2, dense=True).M_AR  # about the base centre
        r6 = np.kron(np.eye(2), pl.rotation)
        t = np.eye(6)  # u_A = u_P + θ × (A − P): from the reference point P = 0 to A = translation
        t[:3, 3:] = -skew(pl.translation)
        total += t.T @ r6 @ m_ar @ r6.T @ t
    np.testing.assert_allclose(am.rigid_mass(), total, rtol=0, atol=1e-9 * np.abs(total).max())


def test_embedded_cantilever_modes_keep_unit_modal_mass(pair):
    am = assemble_bodies(pair)
    res = cantilever_modes(pair[1].model, n_modes=4, dense=True)
    e = am.embed(1, res.phi_E)
    np.testing.assert_allclose(e.T @ (am.M @ e), np.eye(4), atol=1e-10)
    np.testing.assert_allclose(np.diag(e.T @ (am.K @ e)), res.omega2, rtol=1e-9)


@pytest.mark.parametrize("rotation, translation, name", [
    (np.diag([1.0, 1.0, -1.0]), [0, 0, 0], "rotation"),  # a reflection
    (2 * np.eye(3), [0, 0, 0], "rotation"),
    (np.eye(3), [0, np.nan, 0], "translation"),
])
def test_bad_placement_names_the_field(pair, rotation, translation, name):
    with pytest.raises(FEInputError, match=name):
        Placement(pair[0].model, rotation, translation)


GIMBAL_DEG = (0.0, 45.0, 90.0, 135.0, 180.0)


def _gimbal(models, alpha_deg):
    """Transmitter fixed, receiver turned by R_x(α) about t1 through B* = 0 (the study's layout)."""
    turn = _rot([1.0, 0.0, 0.0], np.radians(alpha_deg))
    return [Placement(models[0], np.eye(3), [-0.9, 0.0, -2.0]), Placement(models[1], turn, turn @ [2.1, 0.0, -2.0])]


@pytest.fixture(scope="module", params=[("solid", 8), ("beam", 8)], ids=["solid", "beam"])
def coarse(request):
    """The two bodies on the coarse mesh (solid: 4 038 assembled DOF) and the roots wanted."""
    family, n = request.param
    return [build_model(transmitter(), family, "coarse"), build_model(receiver(), family, "coarse")], n


@pytest.fixture(scope="module")
def whole_models(coarse):
    """{α (deg): (the assembled spacecraft, its whole-model Lanczos solve)} on the first method: the
    reference of every method's solve through B* (the methods' whole-model solves agree to
    round-off, tests/fem/test_solver.py)."""
    models, n = coarse
    return {a: (am, free_free_modes(am, n, factor_method=available_methods()[0]))
            for a in GIMBAL_DEG for am in [assemble_bodies(_gimbal(models, a))]}


@pytest.mark.parametrize("method", [m for m in available_methods() if m != "superlu-colamd"])
def test_solve_through_the_reference_node_is_the_full_model(coarse, whole_models, method):
    """At 0/45/90/135/180°, one interior factor per body (two in all, for five angles): the same
    count of roots, the elastic roots to 1e-8 relative, the same mode spaces (each of today's
    modes lies in the span of the new modes of its degenerate group: group MAC = 1), six rigid
    roots."""
    models, n = coarse
    interiors = InteriorFactors()
    for a in GIMBAL_DEG:
        am, full = whole_models[a]
        new = free_free_modes(am, n, factor_method=method, interiors=interiors)
        assert new.eigenvalues.size == full.eigenvalues.size
        np.testing.assert_allclose(new.elastic_frequencies_hz, full.elastic_frequencies_hz, rtol=1e-8, atol=0)
        assert np.abs(new.rigid_frequencies_hz).max() < RIGID_ROOT_TOL_HZ
        cross = (full.elastic_modes.T @ (am.M @ new.elastic_modes)) ** 2
        group_mac = [cross[np.ix_(g, g)].sum(axis=1) for g in degenerate_groups(full.elastic_frequencies_hz)]
        np.testing.assert_allclose(np.concatenate(group_mac), 1.0, atol=1e-8)
    assert interiors.n_factorizations == 2


def test_partitions_reused_across_gimbal_angles_give_the_same_matrices(coarse):
    """assemble_bodies with a cache: each body partitioned once for the five angles (B* sits at
    one place in each body), K and M equal to a fresh assembly to round-off; an untilted body's
    blocks are its partition's own (no turn)."""
    models, _ = coarse
    interiors = InteriorFactors()
    for a in GIMBAL_DEG:
        fresh, cached = assemble_bodies(_gimbal(models, a)), assemble_bodies(_gimbal(models, a), interiors=interiors)
        for name in ("K", "M"):
            ref = getattr(fresh, name)
            assert abs(getattr(cached, name) - ref).max() <= 1e-14 * abs(ref).max()
    assert len(interiors._parts) == 2
    assert cached.parts[0] is interiors.partition(models[0], cached.placements[0].region, [0.9, 0.0, 2.0])


def test_eliminated_factor_is_a_factor_of_the_shifted_matrix(pair):
    """A x = b by the block elimination, and A = F Fᵀ where the half solves exist (the
    Cholesky paths), with A = K − σM of the tilted pair; a body placed twice is factored once."""
    sigma = -(2 * np.pi) ** 2
    twice = [pair[0], Placement(pair[0].model, TILT, [1.5, 0.2, -2.0])]
    for placed, n_factors in ((pair, 2), (twice, 1)):
        am = assemble_bodies(placed)
        a = (am.K - sigma * am.M).toarray()
        b = np.random.default_rng(1).standard_normal((am.n_dof, 3))
        for method in [m for m in available_methods() if m != "superlu-colamd"]:
            interiors = InteriorFactors()
            f = _eliminated_factor(am, sigma, interiors, method)
            assert interiors.n_factorizations == n_factors
            np.testing.assert_allclose(a @ f.solve(b), b, atol=1e-9 * np.abs(b).max())
            np.testing.assert_allclose(a @ f.solve(b[:, 0]), b[:, 0], atol=1e-9 * np.abs(b).max())
            if f.forward is not None:
                np.testing.assert_allclose(f.forward(a @ f.backward(b)), b, atol=1e-9 * np.abs(b).max())


def _group_mac(full, new, m):
    """Each of ``full``'s elastic modes' squared M-cosine to the span of ``new``'s modes of its
    degenerate group (1: the same mode space)."""
    cross = (full.elastic_modes.T @ (m @ new.elastic_modes)) ** 2
    return np.concatenate([cross[np.ix_(g, g)].sum(axis=1) for g in degenerate_groups(full.elastic_frequencies_hz)])


@pytest.fixture(scope="module")
def coarse_modes(coarse):
    """Each coarse body's cantilever modes, twice as many as the roots wanted (the truth's 2n)."""
    models, n = coarse
    return [cantilever_modes(m, n_modes=2 * n) for m in models]


def test_ritz_roots_are_the_full_models_within_their_certified_bounds(coarse, coarse_modes, whole_models):
    """At 0/45/90/135/180°, one interior basis per body: the same count of roots as the
    whole-model Lanczos, the elastic roots to 1e-8 relative and inside each root's certified
    bound, the bound within RITZ_RTOL, the same mode spaces, six rigid roots."""
    models, n = coarse
    interiors = InteriorFactors()
    for a in GIMBAL_DEG:
        am = assemble_bodies(_gimbal(models, a), interiors=interiors)
        full = whole_models[a][1]
        new = free_free_ritz_modes(am, n, interiors, coarse_modes)
        assert new.eigenvalue_bound is not None and "Ritz" in new.factor_method
        assert new.eigenvalues.size == full.eigenvalues.size
        np.testing.assert_allclose(new.elastic_frequencies_hz, full.elastic_frequencies_hz, rtol=1e-8, atol=0)
        gap = np.abs(new.eigenvalues - full.eigenvalues)[N_RIGID:]
        assert np.all(gap <= new.eigenvalue_bound[N_RIGID:] + 1e-12 * full.eigenvalues[N_RIGID:])
        assert new.checks()["elastic_root_bound_max_rel"]["passed"] and new.elastic_bound_rel <= RITZ_RTOL
        assert np.abs(new.rigid_frequencies_hz).max() < RIGID_ROOT_TOL_HZ
        np.testing.assert_allclose(_group_mac(full, new, am.M), 1.0, atol=1e-8)
        np.testing.assert_allclose(new.modes.T @ (am.M @ new.modes), np.eye(new.modes.shape[1]), atol=1e-10)
    assert interiors.n_factorizations == 4 and len(interiors._bases) == 2  # K_II − σM_II and K_II − τM_II per body


def test_a_one_block_basis_has_large_errors_and_bounds_that_hold_them(coarse, coarse_modes):
    """The bound is a bound, not an estimate: with one Krylov block the roots are off by far
    more than RITZ_RTOL, and every root of the full model still lies within its bound."""
    models, n = coarse
    interiors = InteriorFactors()
    am = assemble_bodies(_gimbal(models, 60.0), interiors=interiors)
    sigma = -(2 * np.pi) ** 2
    bases = [interiors.ritz_basis(pl, part, pl.rotation.T @ (am.reference_point - pl.translation), modes, sigma,
                                  "auto", 1) for pl, part, modes in zip(am.placements, am.parts, coarse_modes)]
    theta, _, bound, _ = _certified_ritz_pairs(am, bases, sigma, N_RIGID + n, 0.0, 0.0,
                                               _elimination(am, sigma, interiors, "auto"))
    exact = free_free_modes(am, n).eigenvalues[:theta.size]
    err = (theta - exact)[N_RIGID:]
    assert np.all(err >= -1e-9 * exact[N_RIGID:])  # Rayleigh–Ritz: upper bounds
    assert err.max() > 100 * RITZ_RTOL * exact[-1]
    assert np.all(err <= bound[N_RIGID:])


def test_ritz_solve_falls_back_to_lanczos_above_the_cantilever_modes_given(coarse):
    """Two cantilever modes per body cannot hold the eighth elastic root: the placement is solved
    by Lanczos (its roots are free_free_modes'), and the method says why."""
    models, n = coarse
    few = [cantilever_modes(m, n_modes=2) for m in models]
    interiors = InteriorFactors()
    am = assemble_bodies(_gimbal(models, 45.0), interiors=interiors)
    new = free_free_ritz_modes(am, n, interiors, few)
    assert new.eigenvalue_bound is None and "Lanczos" in new.factor_method
    np.testing.assert_allclose(new.eigenvalues, free_free_modes(am, n).eigenvalues, rtol=1e-8, atol=1e-6)


def test_ritz_solve_names_modes_of_another_body(coarse, coarse_modes):
    models, n = coarse
    am = assemble_bodies(_gimbal(models, 0.0))
    with pytest.raises(FEInputError, match=r"body_modes\[0\]"):
        free_free_ritz_modes(am, n, InteriorFactors(), coarse_modes[::-1])


def test_a_root_missing_from_the_bases_sends_the_placement_to_lanczos(coarse):
    """Four transmitter modes, the 4th one of a degenerate pair that takes no load through the
    joint (so its partner, also a root of the model, is in no basis), asked for five roots:
    the count shift τ lies below the wanted roots, the placement goes to Lanczos, which finds
    the pair whole."""
    models, _ = coarse
    if models[0].family != "solid":
        pytest.skip("the solid's ovalling pair")
    cut = cantilever_modes(models[0], n_modes=40).leading(4)
    assert cut.omega2[3] / cut.omega2[2] - 1 > 0.1  # the 4th mode opens the pair at 33.8 Hz
    interiors = InteriorFactors()
    am = assemble_bodies(_gimbal(models, 60.0), interiors=interiors)
    new = free_free_ritz_modes(am, 5, interiors, [cut, cantilever_modes(models[1], n_modes=40)])
    full = free_free_modes(am, 5)
    assert "Lanczos" in new.factor_method and new.eigenvalues.size == full.eigenvalues.size == N_RIGID + 6


def test_the_count_at_tau_matches_the_whole_models_roots_below_it(coarse, coarse_modes):
    """Sylvester's count of the roots below τ from the bodies' cantilever counts and the 6 × 6
    Schur complement at τ equals the count of the whole-model Lanczos roots below τ, with one
    InteriorFactors for two gimbal angles and for placements that move the reference point in
    the bodies (its D(τ) belongs to the point)."""
    from fem.assembled import _body_point, _count_shift
    models, n = coarse
    interiors = InteriorFactors()
    tau = _count_shift(coarse_modes)
    moved = [Placement(models[0], np.eye(3), [-0.6, 0.2, -1.7]), Placement(models[1], TILT, TILT @ [2.4, -0.1, -2.3])]
    for placed in (_gimbal(models, 0.0), _gimbal(models, 90.0), moved):
        am = assemble_bodies(placed, interiors=interiors)
        parts = [interiors.dynamic_stiffness(pl, part, _body_point(am, i), m, tau)
                 for i, (pl, part, m) in enumerate(zip(am.placements, am.parts, coarse_modes))]
        turns = [pl.reference_turn for pl in am.placements]
        schur = sum(r @ d @ r.T for r, (d, _) in zip(turns, parts))
        count = sum(c for _, c in parts) + int(np.sum(np.linalg.eigvalsh(schur) < 0))
        roots = free_free_modes(am, 4 * n).eigenvalues
        assert roots[-1] > tau and count == int(np.sum(roots < tau))
    assert len(interiors._counts) == 4  # two points per body
