"""brm.studies.truth: the component-mode synthesis (Eq 12–18, 24–25) against the assembled
spacecraft solved as one FE model (fem.assembled) on the same tiny hex20 meshes.

What could fail: exactness with every cantilever mode kept, the Rayleigh–Ritz bound with fewer,
six rigid roots, the full model's rigid mass against both bodies' M_AR moved to B* by Eq 16,
the synthesis basis against Eq 24's M, and the study's own self-checks.
"""

import numpy as np
import pytest

from brm_dyn.freefree.fe_case import fe_free_free, fe_system
from brm_dyn.spacecraft.layout import BODIES, load_layout
from brm_dyn.spacecraft.transforms import transform_to_body
from brm.studies.truth import TOLERANCE_PCT, free_free_truth, placements
from fem.assembled import N_RIGID, RIGID_ROOT_TOL_HZ, assemble_bodies, free_free_modes
from fem.body import receiver, transmitter
from fem.modal_export import as_modal_set
from fem.model import build_model
from fem.modes import cantilever_modes

COUNTS = {"n_theta": 6, "n_r": 1, "n_z": 2}  # 342 DOF per body: dense solves in milliseconds
ANGLES = np.radians([0.0, 60.0, 135.0])


@pytest.fixture(scope="module")
def tiny():
    models = {"transmitter": build_model(transmitter(), "solid", **COUNTS),
              "receiver": build_model(receiver(), "solid", **COUNTS)}
    return models, load_layout()


def _sets(models, n=None):
    res = {b: cantilever_modes(m, n_modes=n or (m.n_dof - 90), dense=True) for b, m in models.items()}
    return res, {b: as_modal_set(r, checks={}) for b, r in res.items()}


def test_synthesis_with_every_mode_is_the_full_model(tiny):
    models, layout = tiny
    res, sets = _sets(models)
    assert all(r.n_modes == r.part.interior.size for r in res.values())  # every cantilever mode
    for a in ANGLES:
        am = assemble_bodies(placements(layout, models, a))
        full = free_free_modes(am, am.n_dof - N_RIGID, dense=True).elastic_frequencies_hz
        cms = fe_free_free(sets, layout, [a]).frequencies_hz[0].real
        np.testing.assert_allclose(cms, full, rtol=1e-8)


def test_fewer_modes_every_root_at_or_above_and_falling(tiny):
    models, layout = tiny
    _, sets = _sets(models, 12)
    for a in ANGLES:
        am = assemble_bodies(placements(layout, models, a))
        full = free_free_modes(am, 24, dense=True)
        assert np.sum(np.abs(full.frequencies_hz) < RIGID_ROOT_TOL_HZ) == N_RIGID
        f = full.elastic_frequencies_hz
        c6 = fe_free_free(sets, layout, [a], n_modes=6).frequencies_hz[0].real
        c12 = fe_free_free(sets, layout, [a], n_modes=12).frequencies_hz[0].real
        assert np.all(c6 >= f[:c6.size] * (1 - 1e-10)) and np.all(c12 >= f[:c12.size] * (1 - 1e-10))
        assert np.all(c12[:c6.size] <= c6 * (1 + 1e-10))  # more modes: no root rises
        assert np.max(c6 / f[:c6.size] - 1) > 1e-3  # and the bound is not trivially tight


def test_full_mass_is_both_bodies_moved_to_b_star_by_eq16(tiny):
    models, layout = tiny
    res, sets = _sets(models, 4)
    system = transform_to_body(layout, {b: r.M_AR for b, r in res.items()}, {b: r.M_AE for b, r in res.items()},
                               ANGLES)
    for i, a in enumerate(ANGLES):
        m = assemble_bodies(placements(layout, models, a)).rigid_mass()
        assert np.linalg.norm(m - system.M_ARO[i]) <= 1e-9 * np.linalg.norm(system.M_ARO[i])


def test_synthesis_basis_reproduces_eq24(tiny):
    models, layout = tiny
    res, sets = _sets(models, 5)
    a = ANGLES[2]
    am = assemble_bodies(placements(layout, models, a))
    psi = np.hstack([am.embed(i, res[b].phi_E) for i, b in enumerate(BODIES)] + [am.rigid_modes()])
    _, m24, k24, _ = fe_system(sets, layout, [a])
    np.testing.assert_allclose(psi.T @ (am.M @ psi), m24[0], atol=1e-9 * np.abs(m24).max())
    np.testing.assert_allclose(psi.T @ (am.K @ psi), k24[0], atol=1e-9 * np.abs(k24).max())


def test_study_checks_pass_and_converged_roots_are_within_tolerance(tiny):
    models, layout = tiny
    alpha = np.radians(np.linspace(0.0, 180.0, 7))
    t = free_free_truth(models, None, layout, 12, alpha, (0.0, 90.0), "solid")
    assert all(c["passed"] for c in t.checks.values()), t.checks
    assert t.n_modes_reference == 24 and t.hz.shape == (7, 24) and set(t.solve_s) == {0.0, 90.0}
    assert sorted(t.ids[3]) == list(range(24))  # a permutation at every angle
    conv = t.converged_roots
    assert conv.size and np.all(t.stated_error_pct[:, conv] <= TOLERANCE_PCT)
    for a, err in t.truth_sorted_pct.items():
        assert np.all(err[conv] <= TOLERANCE_PCT)
    paired = t.truth[t.truth["cms_root"].isin(conv + 1)]
    assert paired["mac"].min() > 0.99


def test_study_on_the_main_jobs_solves_is_the_study_on_its_own(tiny):
    """The main job hands the study its 2n-mode cantilever solves (more modes than 2n allowed):
    the same roots, errors and truth as the study solving them itself."""
    from fem.scaling import cantilever_modes_shared
    models, layout = tiny
    alpha = np.radians([0.0, 90.0])
    own = free_free_truth(models, None, layout, 6, alpha, (90.0,), "solid")
    given = free_free_truth(models, None, layout, 6, alpha, (90.0,), "solid",
                            solved=cantilever_modes_shared(models, None, 14))
    np.testing.assert_allclose(given.hz, own.hz, rtol=1e-10)
    np.testing.assert_allclose(given.stated_error_pct, own.stated_error_pct, rtol=1e-6, atol=1e-8)
    np.testing.assert_allclose(given.truth_sorted_pct[90.0], own.truth_sorted_pct[90.0], rtol=1e-6, atol=1e-8)
