"""The report's tables as pandas DataFrames (each is also written as CSV next to report.md).

Frequencies in Hz unless the column says rad/s; differences in percent, (ours / theirs − 1)·100.
"""

import numpy as np
import pandas as pd

from brm_dyn.freefree.eigen import self_checks as freefree_self_checks
from fem.checks import check_record
from modal_data import DOF_NAMES, degenerate_groups, distinct_frequencies
from brm_kernel.thesis import (FIGURE12_NASTRAN_HZ, FIGURE13_SIMULATION_HZ, FIGURE17_SINGLE_BODY_RAD_S,
                               FIGURE17_WITH_COUPLING_RAD_S, FIGURE17_ZERO_ROWS)

THESIS_FLEXIBILITY_FACTOR = 0.1  # Figure 13 = Figure 12 / 10 (section V.C.1.b)


def modes_vs_nastran(sets: dict) -> pd.DataFrame:
    """Per body, model and mode: our cantilever frequency and type beside Figure 12 (NASTRAN)
    and Figure 13 (NASTRAN ÷ 10), compared by mode index."""
    rows = []
    for (body, model), s in sets.items():
        nastran, sim = FIGURE12_NASTRAN_HZ[body], FIGURE13_SIMULATION_HZ[body]
        for k in range(min(s.n_modes, len(nastran))):
            f = float(s.frequencies_hz[k])
            rows.append({"body": body, "model": model, "mode": k + 1, "ours_hz": f, "type": s.mode_types[k],
                         "figure12_nastran_hz": nastran[k], "diff_vs_figure12_pct": 100 * (f / nastran[k] - 1),
                         "ours_x0.1_hz": f * THESIS_FLEXIBILITY_FACTOR, "figure13_hz": sim[k],
                         "diff_x0.1_vs_figure13_pct": 100 * (f * THESIS_FLEXIBILITY_FACTOR / sim[k] - 1)})
    return pd.DataFrame(rows)


def _typed_distinct(modal_set, n: int = 6) -> dict:
    """{(type, occurrence): Hz} of the first ``n`` distinct modes (pairs counted once)."""
    out, seen = {}, {}
    for g in degenerate_groups(modal_set.frequencies_hz)[:n]:
        t = modal_set.mode_types[g[0]]
        seen[t] = seen.get(t, 0) + 1
        out[(t, seen[t])] = float(modal_set.frequencies_hz[g[0]])
    return out


def model_form(sets: dict) -> pd.DataFrame:
    """Each model's distinct modes against the solid's mode *of the same type and order* (a
    beam has no ovalling modes, so those rows exist only for shell and solid)."""
    rows = []
    for (body, model), s in sets.items():
        ref = sets.get((body, "solid"))
        if ref is None:
            continue
        ours, theirs = _typed_distinct(s), _typed_distinct(ref, n=12)
        for (t, k), f in ours.items():
            if (t, k) in theirs:
                rows.append({"body": body, "model": model, "mode": f"{t} {k}", "ours_hz": f,
                             "solid_hz": theirs[(t, k)], "diff_vs_solid_pct": 100 * (f / theirs[(t, k)] - 1)})
    # the header row even without a solid (a beam-only run): a CSV pandas reads as an empty table
    return pd.DataFrame(rows, columns=["body", "model", "mode", "ours_hz", "solid_hz", "diff_vs_solid_pct"])


def convergence(results: dict, level: str, solve) -> pd.DataFrame:
    """First six distinct frequencies of the transmitter at the run's mesh level against the
    next coarser level (``solve(model, level)`` → cantilever result); empty for ``coarse``."""
    coarser = {"default": "coarse", "fine": "default"}.get(level)
    rows = []
    if coarser is None:  # the header row alone: a CSV pandas reads as an empty table
        return pd.DataFrame(rows, columns=["model", "distinct_mode", f"{level}_hz", "change_pct", f"{level}_dof"])
    for model, res in results.items():
        other = solve(model, coarser)
        f, fc = distinct_frequencies(res.frequencies_hz, 6), distinct_frequencies(other.frequencies_hz, 6)
        for k in range(min(f.size, fc.size)):
            rows.append({"model": model, "distinct_mode": k + 1, f"{level}_hz": f[k], f"{coarser}_hz": fc[k],
                         "change_pct": 100 * (f[k] / fc[k] - 1),
                         f"{level}_dof": res.model.n_dof, f"{coarser}_dof": other.model.n_dof})
    return pd.DataFrame(rows)


def _root_cell(w: complex) -> str:
    return f"{w.imag:.4f}i" if w.imag != 0.0 else f"{w.real:.4f}"


def figure17(with_coupling, without_coupling) -> pd.DataFrame:
    """Figure 17 (rad/s, α = 0) beside our Eq 25 roots of the thesis set; imaginary roots are
    written as ``…i`` and marked, matched to the thesis's three "0" rows."""
    w = with_coupling.omega_rad_s[0]
    wo = without_coupling.omega_rad_s[0]
    unstable = with_coupling.unstable[0]
    imag, real = w[unstable], np.sort(w[~unstable].real)
    single = np.sort(np.concatenate([FIGURE17_SINGLE_BODY_RAD_S[b] for b in FIGURE17_SINGLE_BODY_RAD_S]))
    thesis_with = [0.0] * FIGURE17_ZERO_ROWS + list(FIGURE17_WITH_COUPLING_RAD_S)
    ours_with = [complex(0, v) for v in np.sort(imag.imag)[::-1]] + [complex(v) for v in real]
    rows = []
    for k in range(len(single)):
        ow = ours_with[k] if k < len(ours_with) else complex(np.nan)
        rows.append({"row": k + 1, "thesis_with_coupling_rad_s": thesis_with[k],
                     "ours_with_coupling_rad_s": _root_cell(ow), "imaginary": bool(ow.imag != 0.0),
                     "diff_with_rad_s": "" if ow.imag != 0.0 else f"{ow.real - thesis_with[k]:+.4f}",
                     "thesis_without_coupling_rad_s": single[k],
                     "ours_without_coupling_rad_s": float(np.sort(wo.real)[k]),
                     "diff_without_rad_s": float(np.sort(wo.real)[k] - single[k])})
    return pd.DataFrame(rows)


def coupling(comparisons: dict) -> pd.DataFrame:
    """FE M_AEO (first five modes, rx ry rz at B*, α = 0) beside Figure 14, with row-norm
    ratios, and the bound ratio (≤ 1 physical) of each body and of the spacecraft."""
    rows = []
    for model, c in comparisons.items():
        for body, fe in c.fe_M_AEO.items():
            for k in range(fe.shape[0]):
                rows.append({"model": model, "body": body, "mode": k + 1,
                             **{f"fe_{a}": fe[k, i] for i, a in enumerate(("rx", "ry", "rz"))},
                             **{f"figure14_{a}": c.thesis_M_AEO[k, i] for i, a in enumerate(("rx", "ry", "rz"))},
                             "row_norm_ratio_fe_over_thesis": c.row_norm_ratio[body][k],
                             "fe_bound_ratio": c.fe_bound[body], "thesis_bound_ratio": c.thesis_bound[body]})
        rows.append({"model": model, "body": "spacecraft", "fe_bound_ratio": c.fe_bound["spacecraft"],
                     "thesis_bound_ratio": c.thesis_bound["spacecraft"]})
    return pd.DataFrame(rows)


CALCULIX_RTOL = 1e-5  # issue 3: frequencies and participation factors equal to 1e-5


def _check_rows(scope: str, records) -> list:
    """Rows of the check table from (name, {value, limit, passed}) pairs."""
    return [{"scope": scope, "check": name, "value": c["value"], "limit": c["limit"],
             "status": "PASS" if c["passed"] else "FAIL"} for name, c in records]


def checks(sets: dict, freefree: dict, calculix: pd.DataFrame | None = None, truth: dict | None = None) -> pd.DataFrame:
    """Every self-check with its figure, limit and PASS/FAIL: the FE checks of each modal set,
    per model the free-free solve (rigid modes found at every angle, residual), the CalculiX
    cross-check of the transmitter solid when it ran, and the free-free truth study's checks
    (``truth``: {model: brm.studies.truth.ModelTruth})."""
    rows = []
    for model, t in (truth or {}).items():
        rows += _check_rows(f"truth.{model}", t.checks.items())
    if calculix is not None:
        rows += _check_rows("calculix.transmitter.solid",
                            ((key, check_record(calculix.attrs[key], CALCULIX_RTOL))
                             for key in ("max_freq_rel_diff", "max_participation_rel_diff")))
    for (body, model), s in sets.items():
        rows += _check_rows(f"{body}.{model}", s.checks.items())
    for model, r in freefree.items():
        rows += _check_rows(f"freefree.{model}", ((c["check"], c) for c in freefree_self_checks(r)))
    return pd.DataFrame(rows)


def effective_mass_captured(sets: dict) -> pd.DataFrame:
    """Cumulative effective-mass fraction (of M_AR's diagonal, about A) the run's modes capture."""
    rows = []
    for (body, model), s in sets.items():
        cum = s.effective_mass_fraction["cumulative"][-1]
        rows.append({"body": body, "model": model, "n_modes": s.n_modes,
                     **{f"captured_{d}": float(v) for d, v in zip(DOF_NAMES, cum)}})
    return pd.DataFrame(rows)


def timing_summary(times: dict) -> str:
    """The wall-time table; an indented key is a part of the stage above it (not added again). The
    last row sums the stages: the background stages ran beside the others, so the run's elapsed
    time is less."""
    total = sum(v for k, v in times.items() if not k.startswith(" "))
    w = max([16, *map(len, times)])
    lines = [f"{'stage':<{w}} wall time (s)"] + [f"{k:<{w}} {v:10.2f}" for k, v in times.items()]
    return "\n".join(lines + [f"{'sum of the stages':<{w}} {total:10.2f}"])
