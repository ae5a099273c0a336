"""Statistics of a sample table: moments and quantiles with bootstrap confidence intervals, the
estimates' convergence with N, and Sobol indices (SALib's Saltelli / Jansen estimators).

Each output is summarized over the rows where it is finite (a failed sample, or a free-free
root outside the converged band, is left out and counted: column ``n``). Confidence intervals
are percentile bootstraps at ``CONFIDENCE`` over ``N_BOOTSTRAP`` resamples of those rows,
seeded with the study's seed (the same table gives the same intervals); a 0/1 output (a root
below the control bandwidth) has the Wilson interval of its probability. In a Sobol design
every row is marginally a draw of the inputs (A, B and each AB_i column-wise), so the summary
uses them all; its rows are correlated in blocks of D + 2, which the bootstrap ignores (it is
the i.i.d. interval, stated in uq.md).

Sobol first-order S1 and total ST indices per output and input: SALib.analyze.sobol with
``calc_second_order=False`` on the design of brm.uq.sampling (N (D + 2) rows in SALib's
order), its own bootstrap confidence half-widths (``S1_conf``, ``ST_conf``, 95 %). An output
is left out (and named, :func:`sobol_indices`) where some row has no finite value (the
estimator needs every row) or where it does not vary.
"""

import math

import numpy as np
import pandas as pd
from scipy import stats

from brm.uq.sampling import salib, salib_problem

QUANTILES = (0.05, 0.5, 0.95)
CONFIDENCE = 0.95
N_BOOTSTRAP = 400
SUMMARY_COLUMNS = ("output", "mean", "std", "q05", "q50", "q95", "mean_ci_low", "mean_ci_high",
                   "n", "q05_ci_low", "q05_ci_high", "q95_ci_low", "q95_ci_high")
SOBOL_COLUMNS = ("output", "input", "S1", "S1_conf", "ST", "ST_conf")
CONVERGENCE_FRACTIONS = (1 / 16, 1 / 8, 1 / 4, 1 / 2, 1.0)


def _finite(table: pd.DataFrame, output: str) -> np.ndarray:
    ok = table["status"] == "ok" if "status" in table else np.ones(len(table), bool)
    x = pd.to_numeric(table.loc[ok, output], errors="coerce").to_numpy(float)
    return x[np.isfinite(x)]


def wilson_interval(successes: int, n: int, confidence: float = CONFIDENCE) -> tuple:
    """(low, high) Wilson score interval of a binomial proportion: successes of n trials at
    ``confidence`` (two-sided), p̂ = s/n, z the normal quantile,
    (p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n); (nan, nan) for n = 0. Unlike the
    bootstrap it stays inside [0, 1] and is not empty at p̂ = 0 or 1."""
    if n == 0:
        return math.nan, math.nan
    z = stats.norm.ppf(0.5 + confidence / 2)
    p = successes / n
    centre, half = p + z * z / (2 * n), z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    low = 0.0 if successes == 0 else (centre - half) / (1 + z * z / n)  # exactly 0 (1) there, not rounded
    high = 1.0 if successes == n else (centre + half) / (1 + z * z / n)
    return low, high


def summary(table: pd.DataFrame, outputs, seed: int, binary=()) -> pd.DataFrame:
    """One row per output (SUMMARY_COLUMNS; the first eight are uq_summary.csv's contract):
    mean, standard deviation (ddof 1), 5/50/95 % quantiles (linear interpolation), bootstrap
    intervals of the mean and of the 5 % and 95 % quantiles, and the count of finite values.
    For the 0/1 outputs in ``binary`` the mean is a probability and its interval the Wilson
    score interval (:func:`wilson_interval`) instead of the bootstrap's."""
    rng = np.random.default_rng(seed)
    lo_q, hi_q = 100 * (1 - CONFIDENCE) / 2, 100 * (1 + CONFIDENCE) / 2
    rows = []
    for name in outputs:
        x = _finite(table, name)
        row = dict.fromkeys(SUMMARY_COLUMNS, np.nan) | {"output": name, "n": x.size}
        if x.size:
            q = np.quantile(x, QUANTILES)
            row.update(mean=x.mean(), std=x.std(ddof=1) if x.size > 1 else np.nan, q05=q[0], q50=q[1], q95=q[2])
            boot = x[rng.integers(0, x.size, (N_BOOTSTRAP, x.size))]
            row["mean_ci_low"], row["mean_ci_high"] = np.percentile(boot.mean(axis=1), [lo_q, hi_q])
            bq = np.quantile(boot, [QUANTILES[0], QUANTILES[2]], axis=1)
            row["q05_ci_low"], row["q05_ci_high"] = np.percentile(bq[0], [lo_q, hi_q])
            row["q95_ci_low"], row["q95_ci_high"] = np.percentile(bq[1], [lo_q, hi_q])
            if name in binary:
                row["mean_ci_low"], row["mean_ci_high"] = wilson_interval(int(np.sum(x == 1.0)), x.size)
        rows.append(row)
    return pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))


def convergence(table: pd.DataFrame, outputs, block: int = 1) -> pd.DataFrame:
    """The estimates on the first fraction (CONVERGENCE_FRACTIONS) of the base samples (``block``
    rows each: 1 for Monte Carlo, D + 2 for a Sobol design, whose prefixes are Saltelli designs
    too): output, n_base, n (finite values), mean, its normal-theory 95 % half-width
    1.96 std / √n, std, q05, q95."""
    n_base = len(table) // block
    rows = []
    for frac in CONVERGENCE_FRACTIONS:
        k = max(1, int(round(frac * n_base)))
        part = table.iloc[:k * block]
        for name in outputs:
            x = _finite(part, name)
            s = x.std(ddof=1) if x.size > 1 else np.nan
            q = np.quantile(x, [QUANTILES[0], QUANTILES[2]]) if x.size else (np.nan, np.nan)
            rows.append({"output": name, "n_base": k, "n": x.size, "mean": x.mean() if x.size else np.nan,
                         "mean_ci_half": 1.96 * s / np.sqrt(x.size) if x.size > 1 else np.nan, "std": s,
                         "q05": q[0], "q95": q[1]})
    return pd.DataFrame(rows)


def sobol_indices(table: pd.DataFrame, outputs, inputs, seed: int) -> tuple[pd.DataFrame, dict]:
    """(SOBOL_COLUMNS table, {output: why it was left out}) of a Sobol design's table (module
    docstring); ``inputs`` the input columns in design order."""
    sobol = salib("analyze")
    problem = salib_problem(inputs)
    ok = (table["status"] == "ok").to_numpy() if "status" in table else np.ones(len(table), bool)
    rows, skipped = [], {}
    for name in outputs:
        y = pd.to_numeric(table[name], errors="coerce").to_numpy(float)
        bad = ~ok | ~np.isfinite(y)
        if bad.any():
            skipped[name] = f"{int(bad.sum())} of {y.size} rows without a finite value"
            continue
        if np.ptp(y) <= 1e-12 * np.abs(y).max():
            skipped[name] = "does not vary"
            continue
        s = sobol.analyze(problem, y, calc_second_order=False, num_resamples=100, conf_level=CONFIDENCE, seed=seed)
        rows += [{"output": name, "input": inp, "S1": s["S1"][j], "S1_conf": s["S1_conf"][j], "ST": s["ST"][j],
                  "ST_conf": s["ST_conf"][j]} for j, inp in enumerate(inputs)]
    return pd.DataFrame(rows, columns=list(SOBOL_COLUMNS)), skipped
