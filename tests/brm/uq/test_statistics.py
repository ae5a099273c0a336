"""brm.uq.statistics: the Sobol plumbing (design → model → SALib) on the Ishigami function,
whose indices are known in closed form, the summary against direct numpy estimates, the
Wilson interval against scipy's."""

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from brm.uq.distributions import distribution_from_table
from brm.uq.sampling import design
from brm.uq.statistics import SUMMARY_COLUMNS, convergence, sobol_indices, summary, wilson_interval

A, B = 7.0, 0.1  # the Ishigami constants of Saltelli et al. (2008)


def ishigami_indices():
    """Closed-form (S1, ST) of f = sin x1 + a sin² x2 + b x3⁴ sin x1, x_i ~ U(−π, π)."""
    v1 = 0.5 * (1 + B * math.pi**4 / 5) ** 2
    v2 = A**2 / 8
    v13 = B**2 * math.pi**8 * (1 / 18 - 1 / 50)
    v = v1 + v2 + v13
    return np.array([v1, v2, 0.0]) / v, np.array([v1 + v13, v2, v13]) / v


def test_sobol_indices_of_the_ishigami_function_to_0_02():
    pytest.importorskip("SALib", reason="the optional extra 'uq' is not installed")
    dists = {f"x{i}": distribution_from_table({"distribution": "uniform", "low": -math.pi, "high": math.pi}, "x")
             for i in (1, 2, 3)}
    table = design(dists, 2**13, "sobol", seed=11)
    x = table[list(dists)].to_numpy()
    table["status"] = "ok"
    table["y"] = np.sin(x[:, 0]) + A * np.sin(x[:, 1]) ** 2 + B * x[:, 2] ** 4 * np.sin(x[:, 0])
    table["constant"] = 1.0
    sob, skipped = sobol_indices(table, ["y", "constant"], list(dists), seed=11)
    s1, st = ishigami_indices()
    assert np.abs(sob["S1"].to_numpy() - s1).max() < 0.02
    assert np.abs(sob["ST"].to_numpy() - st).max() < 0.02
    assert list(sob["input"]) == ["x1", "x2", "x3"] and skipped == {"constant": "does not vary"}


def test_summary_matches_numpy_and_skips_failed_and_empty_values():
    rng = np.random.default_rng(0)
    y = rng.normal(5.0, 2.0, 4000)
    table = pd.DataFrame({"status": ["ok"] * 3999 + ["failed"], "y": y, "z": np.where(np.arange(4000) < 10, np.nan, y)})
    s = summary(table, ["y", "z"], seed=1).set_index("output")
    assert list(s.reset_index().columns) == list(SUMMARY_COLUMNS)
    ok = y[:3999]
    assert s.loc["y", "n"] == 3999 and s.loc["z", "n"] == 3989
    assert s.loc["y", "mean"] == pytest.approx(ok.mean()) and s.loc["y", "std"] == pytest.approx(ok.std(ddof=1))
    assert s.loc["y", "q95"] == pytest.approx(np.quantile(ok, 0.95))
    half = 1.96 * ok.std(ddof=1) / np.sqrt(ok.size)  # the bootstrap interval ≈ the normal-theory one
    assert s.loc["y", "mean_ci_high"] - s.loc["y", "mean_ci_low"] == pytest.approx(2 * half, rel=0.15)
    assert s.loc["y", "q05_ci_low"] < s.loc["y", "q05"] < s.loc["y", "q05_ci_high"]
    c = convergence(table, ["y"])
    assert list(c["n_base"]) == [250, 500, 1000, 2000, 4000] and c["mean_ci_half"].is_monotonic_decreasing


@pytest.mark.parametrize("successes, n", [(0, 10), (5, 10), (10, 10), (37, 2000), (1999, 2000)])
def test_wilson_interval_matches_scipy(successes, n):
    ref = stats.binomtest(successes, n).proportion_ci(confidence_level=0.95, method="wilson")
    np.testing.assert_allclose(wilson_interval(successes, n), (ref.low, ref.high), rtol=1e-12, atol=1e-15)


def test_a_binary_output_gets_the_wilson_interval_of_its_probability():
    x = np.r_[np.ones(30), np.zeros(170), np.full(5, np.nan)]
    row = summary(pd.DataFrame({"hit": x}), ["hit"], seed=0, binary=["hit"]).iloc[0]
    assert row["n"] == 200 and row["mean"] == pytest.approx(0.15)
    assert (row["mean_ci_low"], row["mean_ci_high"]) == wilson_interval(30, 200)
