"""The report's "Control–structure interaction" section: Figure 18 rerun with the thesis-faithful
configuration, and the linear against the nonlinear stability thresholds (brm.studies.thesis_control,
brm_dyn.control.linear). Writes csi_figure18.csv and csi_thresholds.csv."""

import math
from pathlib import Path

import numpy as np
import pandas as pd

from brm.studies.thesis_control import MARGIN_GAIN_N_M, MARGIN_ZETA, THRESHOLD_CHECK_FACTORS, ControlStudy
from brm.report.inputs import ReportInputs
from brm.report.markdown import md_table, write_table_csv
from brm_kernel.thesis import THESIS_AXIS_INSTABILITY_GAINS


def figure18_table(study: ControlStudy) -> pd.DataFrame:
    return pd.DataFrame([{"gain_N_m": r.gain, "thesis_rate_rad_s": r.thesis_rate_rad_s, "rate_rad_s": r.rate_rad_s,
                          "rate_within_rounding": r.rate_within_rounding, "thesis_angle_rad": r.thesis_angle_rad,
                          "t2_pointing_rad": r.t2_pointing_rad, "angle_within_rounding": r.angle_within_rounding,
                          "full_angle_rad": r.angle_rad} for r in study.figure18])


def threshold_table(study: ControlStudy) -> pd.DataFrame:
    rows = []
    for name, h in study.hypotheses.items():
        label = {"zoh": "ZOH PD at T_s", "rk4": "continuous PD, RK4 step h"}[name]
        rows.append({"model": f"thesis preset, {label}", "period_s": h.period_s,
                     **{f"K_crit_t{i + 1}_N_m": k for i, k in enumerate(h.critical_gains)}})
    T = study.hypotheses["zoh"].period_s
    for label, k in study.fe_critical_gains.items():
        rows.append({"model": f"FE {label}, ZOH PD at T_s", "period_s": T,
                     **{f"K_crit_t{i + 1}_N_m": v for i, v in enumerate(k)}})
    rows.append({"model": "thesis preset, continuous PD", "period_s": np.nan,
                 **{f"K_crit_t{i + 1}_N_m": v for i, v in enumerate(study.continuous_critical_gains)}})
    return pd.DataFrame(rows)


def damped_margins_lines(margins: dict) -> list:
    """The report's line on the study's ``damped_margins`` (brm.studies.thesis_control)."""
    cells = []
    for name, m in margins.items():
        text = ", ".join(f"{w:.6g} rad/s, {pm:.4g}°" for w, pm in m["ours"]) or "none"
        if m["python_control"] is not None:
            text += " (python-control: " + ", ".join(f"{w:.6g} rad/s, {pm:.4g}°" for w, pm in m["python_control"]) + ")"
        cells.append(f"{name}: {text}")
    where = ("" if all(m["python_control"] is not None for m in margins.values())
             else " (python-control not installed: `pip install -e \".[control]\"` adds its numbers)")
    return [f"- Margins of Figure 18's loop (K = {MARGIN_GAIN_N_M:.3g} N·m, τ = 0.01 s) with modal damping "
            f"ζ = {MARGIN_ZETA:g} on every mode — gain crossover and phase margin per axis, ours (loop_crossings) "
            f"and python-control's stability_margins on the same loop{where}: " + "; ".join(cells) + ". Its only "
            "phase crossovers lie below 1e-3 rad/s (the rigid double integrator's −180°); undamped, the margins "
            "are not defined (|L| is unbounded at each mode)."]


def control_structure_interaction(inp: ReportInputs, d: Path) -> str:
    study: ControlStudy | None = inp.control
    if inp.skipped_note("control"):
        return "\n".join(["## Control–structure interaction\n", inp.skipped_note("control")])
    if study is None:
        return ""
    f18, thr = figure18_table(study), threshold_table(study)
    write_table_csv(f18, d / "csi_figure18.csv")
    write_table_csv(thr, d / "csi_thresholds.csv")
    well = f18[f18["gain_N_m"] >= 1.28e6]
    zoh, rk4 = study.hypotheses["zoh"], study.hypotheses["rk4"]
    ordered = np.sort(zoh.critical_gains)
    lo, hi = THRESHOLD_CHECK_FACTORS
    g_lo, g_hi = study.nonlinear_growth[lo], study.nonlinear_growth[hi]
    growth = lambda g: "diverged" if math.isinf(g) else f"×{g:.3g}"  # noqa: E731
    cont = "none up to 1e11 N·m" if np.all(np.isinf(study.continuous_critical_gains)) else str(study.continuous_critical_gains)
    lines = [
        "## Control–structure interaction\n",
        "Thesis-faithful configuration: Eq 8 without the Eq 5 feedforward, τ = 0.01 s, the Eq 10 command, 10 nrad "
        "initial error about t1, the thesis preset plant (Figure 17 ω; Figure 14's pattern at half its largest "
        "physical scale, since Figure 14 itself admits no solution of the Eq 22 loop). Rate error: max |ω_c − ω| over "
        "the last second; the thesis prints one digit (`csi_figure18.csv`).\n",
        md_table(f18, ".3g"), "",
        f"- Rate column: {int(well['rate_within_rounding'].sum())} of {len(well)} well-damped rows (K ≥ 1.28e6, where "
        f"it is the quasi-static tracking lag 2 I ω̈_c/K) round to the thesis's digit; "
        f"{int(f18['rate_within_rounding'].sum())} of {len(f18)} in all (the lightly damped low gains, ζ = τ ω_n ≤ "
        "0.05, ring, and their value at 20 s depends on the phase).",
        f"- Angle column: not the full rotation angle (ours is {np.min(f18['full_angle_rad'] / f18['t2_pointing_rad']):.2g}–"
        f"{np.max(f18['full_angle_rad'] / f18['t2_pointing_rad']):.2g}× the thesis's measure) but the angle between the "
        f"commanded and actual t2 axis, i.e. the t1 component of the error: {int(f18['angle_within_rounding'].sum())} "
        f"of {len(f18)} rows agree within rounding. Its zeros from K = 2.048e7 on are below what arccos of a dot "
        "product resolves in double precision (~1.5e-8 rad); its zeros at 1.28e6 and 5.12e6 are not explained "
        "(ours there are above that). Our angles use atan2 forms, exact to rounding at 1e-12 rad.\n",
        "Stability thresholds (`csi_thresholds.csv`; per axis, the other axes at 1e5 N·m):\n",
        md_table(thr, ".4g"), "",
        f"- A continuous collocated PD loses stability nowhere: critical gain {cont} (eigenvalues of the linear "
        "closed loop, undamped modes).",
        *damped_margins_lines(study.damped_margins),
        f"- Hypothesis, not a finding (the thesis's Simulink model is not available): a sample-and-hold PD at "
        f"T_s = {1e3 * zoh.period_s:.2f} ms puts the first axis at the thesis's "
        f"{THESIS_AXIS_INSTABILITY_GAINS[0]:.3g} N·m (the rate loop's per-sample gain reaches 2 at "
        "K ≈ 2 I_eff/(τ T_s)); the others then come at "
        f"{ordered[1]:.3g} and {ordered[2]:.3g} N·m against the thesis's {THESIS_AXIS_INSTABILITY_GAINS[1]:.3g} and "
        f"{THESIS_AXIS_INSTABILITY_GAINS[2]:.3g} (×{zoh.ratios()[1]:.2f}, ×{zoh.ratios()[2]:.2f}; the thesis's "
        "inertias and layout are not given). A fixed-step RK4 run of a continuous PD at "
        f"h = {1e3 * rk4.period_s:.1f} ms does the same (×{rk4.ratios()[1]:.2f}, ×{rk4.ratios()[2]:.2f}). Neither "
        "explains the thesis's jump of the error by 1e6 for +0.2 % gain: just above a root crossing the growth is slow.",
        *[f"- FE {label}: the ZOH loop at that T_s is unstable at every gain from 1e3 N·m (at 1e5 N·m its worst "
          f"mode grows at {study.fe_growth_per_s[label]:.3g} /s): the hold's phase lag ω T_s/2 at the undamped modes "
          "the loop sees gives them negative damping; the thesis's ×0.1 flexibility factor, modal damping "
          "(brm_dyn.control.linear, ζ) or a faster sample rate avoid it." for label, k in study.fe_critical_gains.items()
          if np.all(np.isnan(k))],
        f"- Linear against nonlinear, ZOH at that T_s: the nonlinear simulation's attitude error over 3 s is "
        f"{growth(g_lo)} at {lo} × the linear K_crit,t1 and {growth(g_hi)} at {hi} ×.",
        f"- Figure 19's NMP-notch row (K = 5.1e7, notches at the preset's first three free-free frequencies, "
        f"ζ_z = −1e-5, ζ_p = 1) is unstable on the continuous linear model, max Re λ = {study.nmp_notch_measure:.3g} /s, "
        "where the thesis reports it stable. In the sampled loop at that T_s it is unstable at every gain too "
        "(the notches' slow roots); the fast rate-loop root leaves the unit circle at "
        f"K = {study.nmp_notch_thresholds['zoh']:.3g} N·m with the compensators' ZOH equivalents (brm_dyn's "
        f"default, as the simulation runs them) and at {study.nmp_notch_thresholds['tustin']:.3g} N·m with Tustin "
        "ones (`--discretization tustin`; the PD's own threshold): the choice of discretization moves that "
        "threshold, not the PD's.\n",
    ]
    return "\n".join(lines)
