"""The attachment fit (brm.studies.attachment_fit): on a synthetic target — the first five
frequencies of a known elastic patch on the coarse solid — bounded least squares from a start
away from it recovers the patch, on the full solves and on the reduced model; the reduced
objective equals the full solve's to RESIDUAL_TOL near a checked patch, and bounds its
frequencies from above everywhere; the mode matching and the sensitivity's Gauss–Newton ends."""

import numpy as np
import pytest

from brm.studies import attachment_fit as af
from fem.body import preset
from fem.model import build_model

TRUE_X = np.array([1.3, 1.4, 150.0, 7.0])  # z_c m, ℓ m, w deg, log10 k: inside the tube
START = np.array([1.7, 1.0, 110.0, 7.6])
# Recovery tolerance per parameter (absolute): 0.1 % of each bound range (4 mm, 0.35°, 0.006 in
# log10 k); measured 2e-7 of the range after 35 evaluations.
TOLERANCE = 1e-3


@pytest.fixture(scope="module")
def synthetic():
    body = preset("transmitter")
    model = build_model(body, af.MODEL, "coarse")
    truth = af.Evaluator(model, np.ones(af.N_TARGET), "coarse")
    target = truth.modes(TRUE_X)[0]
    # frequencies only (type weight 0): the target's own types are not Figure 12's
    ev = af.Evaluator(model, target, "coarse", type_weight=0.0, ordering=truth.ordering)
    lo, hi = af.bounds(body)
    free = np.ones(len(af.PARAMS), bool)
    starts = af.fit_starts(ev, [START], lo, hi, free, max_nfev=40)
    return ev, starts, lo, hi, free


def test_fit_recovers_a_known_patch(synthetic):
    ev, starts, lo, hi, _ = synthetic
    x = starts.loc[0, list(af.PARAMS)].to_numpy(dtype=float)
    assert np.all(np.abs(x - TRUE_X) <= TOLERANCE * (hi - lo)), (x, TRUE_X)
    assert starts.loc[0, "rms_pct"] < 1e-3  # % : the target is reached, not only approached
    assert 0 < starts.loc[0, "evaluations"] <= ev.n_evaluations  # the counter sees every solve (a cache hit is free)


def test_sensitivity_ends_raise_the_rms_by_about_one_point(synthetic):
    ev, starts, lo, hi, free = synthetic
    x = starts.loc[0, list(af.PARAMS)].to_numpy(dtype=float)
    sens = af.sensitivity(ev, x, lo, hi, free)
    rms0 = 100.0 * af.rms(ev.frequency_residuals(x))
    for side in ("down", "up"):
        ok = ~sens[f"{side}_at_bound"]
        rise = sens.loc[ok, f"rms_at_{side}_pct"] - rms0
        assert np.all((rise > 0.7) & (rise < 1.3)), sens  # the Gauss–Newton model within 30 % of the truth
    assert np.all(sens["down_to"] < x) and np.all(sens["up_to"] > x)


def test_type_share_names_the_groups_of_figure12():
    # rows: per-mode group scores (bending_t1, bending_t2, axial, torsion)
    scores = np.array([[0.6, 0.2, 0.0, 0.2], [0.0, 1.0, 0.0, 0.0], [0.1, 0.0, 0.0, 0.3],
                       [0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]])
    np.testing.assert_allclose(af.type_share(scores), [0.8, 1.0, 0.75])


@pytest.fixture(scope="module")
def reduced(synthetic):
    """The reduced objective on the synthetic target, checked at the start and wherever a run stops."""
    ev, _, lo, hi, free = synthetic
    full = af.Evaluator(ev.model, ev.target, "coarse", type_weight=0.0, ordering=ev.ordering)
    red = af.ReducedEvaluator.on(full)
    starts = af.fit_starts(red, [START], lo, hi, free, max_nfev=40)
    return red, starts


def test_reduced_fit_recovers_the_patch_with_a_few_full_solves(synthetic, reduced):
    ev, full_starts, lo, hi, _ = synthetic
    red, starts = reduced
    x = starts.loc[0, list(af.PARAMS)].to_numpy(dtype=float)
    assert np.all(np.abs(x - TRUE_X) <= TOLERANCE * (hi - lo)), (x, TRUE_X)
    assert starts.loc[0, "rms_pct"] < 1e-3  # of the full solve at the end point
    assert red.checks[-1]["max_residual_error"] <= af.RESIDUAL_TOL  # where it stopped, before enrichment
    # the full solves: the springs-free one, the start and each stop (all of the runs on the full path)
    assert starts.loc[0, "full_solves"] == red.full.n_evaluations == len(red.checks) <= 4
    assert full_starts.loc[0, "full_solves"] == full_starts.loc[0, "evaluations"] >= 8 * red.full.n_evaluations


def test_reduced_objective_equals_the_full_solves_to_its_bound_at_sampled_patches(synthetic, reduced):
    """At the sensitivity's ends and within 3 % of each bound range of the checked end point (the
    fit's sensitivity steps are 0.5–4 %), every residual component within RESIDUAL_TOL of the full
    solve's (measured: 4.3e-5 at most); anywhere in the bounds the reduced frequencies at or
    above the full solve's (Rayleigh–Ritz: upper bounds)."""
    _, _, lo, hi, free = synthetic
    red, starts = reduced
    x = starts.loc[0, list(af.PARAMS)].to_numpy(dtype=float)
    full = red.full
    rng = np.random.default_rng(7)
    near = [np.clip(x + 0.03 * (hi - lo) * rng.uniform(-1, 1, x.size), lo, hi) for _ in range(4)]
    for i, row in af.sensitivity(red, x, lo, hi, free).iterrows():
        for side in ("down", "up"):
            near.append(x.copy())
            near[-1][i] = row[f"{side}_to"]
    far = [lo + (hi - lo) * rng.uniform(0.1, 0.9, x.size) for _ in range(3)]
    for p in near:
        assert np.max(np.abs(red.residuals(p) - full.residuals(p))) <= af.RESIDUAL_TOL, p
    for p in near + far:
        assert np.all(red.modes(p)[0] >= full.modes(p)[0] * (1.0 - 1e-12)), p
