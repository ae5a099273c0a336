"""The files of an uncertainty study, written into DIR together (each replaced whole, the
Markdown summary last; brm_kernel.atomic.staged_files):

- ``uq_samples.csv``: one row per evaluation — ``sample``, one column per uncertain input (its
  NAME, SI), ``status`` (ok / failed), ``reason``, then ``<body>_<model>_f<k>_hz`` (cantilever
  mode k, 1-based, FE values), ``freefree_<model>_a<deg>_r<k>_hz`` (free-free root k in sort
  order at α = deg, × frequency_scale; empty where not converged), ``kcrit_t<i>_N_m`` (with a
  controller: the sampled-data critical gain of axis t<i>, N·m; with more than one model
  ``kcrit_<model>_t<i>_N_m``, one per model); then the extras: ``<body>_<model>_f<k>_type``
  (mode type), ``<model>_bound_ratio``, ``freefree_<model>_a<deg>_r<k>_err_pct`` (its stated
  error, %), ``gain_margin_t<i>`` (k_crit / k; ``gain_margin_<model>_t<i>`` with several models),
  ``bandwidth_<model>_a<deg>_hz`` (the control bandwidth, brm.uq.model),
  ``below_bandwidth_<model>_a<deg>`` and ``below_bandwidth_<model>_any`` (1 / 0: the lowest
  free-free root below it; empty where undecided), ``seed``. Floats are written in full (repr)
  precision.
- ``uq_summary.csv``: ``output, mean, std, q05, q50, q95, mean_ci_low, mean_ci_high`` then ``n``
  and the 5 % / 95 % quantiles' intervals (brm.uq.statistics.summary).
- ``uq_convergence.csv``: the estimates on 1/16 … all of the samples (statistics.convergence).
- ``uq_sobol.csv`` (method = "sobol"): ``output, input, S1, S1_conf, ST, ST_conf``.
- ``uq_hist.png`` (histograms of the leading outputs), ``uq_band_<model>.png`` (the 5–95 % band
  and the median of each free-free root over α), ``uq_sobol.png`` (S1 and ST bars), ``uq.md``.
"""

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from brm.uq.config import INPUTS, UQConfig
from brm.uq.model import kcrit_column, margin_column, output_columns
from brm.uq.statistics import CONFIDENCE, convergence, sobol_indices, summary, wilson_interval
from brm_dyn.control.linear import AXES, REFERENCE_GAIN
from brm_dyn.spacecraft.layout import BODIES
from brm.report.markdown import md_table
from brm_kernel.atomic import staged_files

SAVE = {"dpi": 110, "metadata": {"Software": None}}
N_SHOWN_MODES = 3  # leading cantilever modes and free-free roots in the histograms and uq.md


def summary_outputs(cfg: UQConfig) -> list:
    """The numeric outputs that are summarized: the contract's columns, the bound ratios, the
    gain margins, the control bandwidths and the 0/1 "root below the bandwidth" outputs (not
    the mode types or the stated errors)."""
    cols = output_columns(cfg)
    return cols["contract"] + [c for c in cols["extra"] if c.endswith("_bound_ratio")
                               or c.startswith(("gain_margin", "bandwidth_", "below_bandwidth_"))]


def binary_outputs(cfg: UQConfig) -> list:
    """The 0/1 outputs (a root below the control bandwidth): their mean is a probability, its
    interval Wilson's."""
    return [c for c in output_columns(cfg)["extra"] if c.startswith("below_bandwidth_")]


def study_statistics(cfg: UQConfig, table: pd.DataFrame) -> tuple:
    """(summary, convergence, sobol or None, {output: why it has no Sobol indices}) of a study's
    sample table (brm.uq.statistics), as ``python -m brm uq`` and the main job's uq stage
    write them."""
    outputs = summary_outputs(cfg)
    stats = summary(table, outputs, cfg.seed, binary=binary_outputs(cfg))
    conv = convergence(table, outputs, len(cfg.inputs) + 2 if cfg.method == "sobol" else 1)
    sobol, skipped = sobol_indices(table, outputs, cfg.names, cfg.seed) if cfg.method == "sobol" else (None, {})
    return stats, conv, sobol, skipped


def leading_outputs(cfg: UQConfig) -> list:
    """The outputs drawn and tabulated in uq.md: the first modes of each body and the first
    roots at the first angle of the first model, the bound ratio, the critical gains."""
    m = cfg.models[0]
    out = [f"{b}_{m}_f{k}_hz" for b in BODIES for k in range(1, N_SHOWN_MODES + 1)]
    out += [f"freefree_{m}_a{cfg.alpha_deg[0]:g}_r{k}_hz" for k in range(1, min(N_SHOWN_MODES, cfg.n_roots) + 1)]
    out.append(f"{m}_bound_ratio")
    if cfg.controller is not None:
        out += [kcrit_column(cfg, mm, a) for mm in cfg.models for a in AXES]
    return out


def _histograms(table: pd.DataFrame, outputs: list, path) -> None:
    n = len(outputs)
    cols = 3
    fig = Figure(figsize=(4.0 * cols, 2.8 * ((n + cols - 1) // cols)))
    ok = table[table["status"] == "ok"]
    for i, name in enumerate(outputs):
        ax = fig.add_subplot((n + cols - 1) // cols, cols, i + 1)
        x = pd.to_numeric(ok[name], errors="coerce").to_numpy(float)
        x = x[np.isfinite(x)]
        if x.size:
            ax.hist(x, bins=min(50, max(5, x.size // 20)), color="C0", alpha=0.8)
            for q, ls in zip(np.quantile(x, (0.05, 0.5, 0.95)), (":", "-", ":")):
                ax.axvline(q, color="k", ls=ls, lw=0.8)
        else:
            ax.text(0.5, 0.5, "no finite value", ha="center", va="center", transform=ax.transAxes)
        ax.set_title(f"{name} (n = {x.size})", fontsize=8)
        ax.tick_params(labelsize=7)
    fig.suptitle("Distributions over the samples (lines: 5, 50, 95 %)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, format="png", **SAVE)


def _band(summary: pd.DataFrame, cfg: UQConfig, model: str, path) -> None:
    fig = Figure(figsize=(7.5, 5.0))
    ax = fig.add_subplot(1, 1, 1)
    s = summary.set_index("output")
    a = np.asarray(cfg.alpha_deg)
    order = np.argsort(a)
    for k in range(1, cfg.n_roots + 1):
        names = [f"freefree_{model}_a{x:g}_r{k}_hz" for x in a[order]]
        lo, med, hi = (s.loc[names, c].to_numpy(float) for c in ("q05", "q50", "q95"))
        if np.isnan(med).all():  # not converged at any angle: not drawn
            continue
        colour = f"C{(k - 1) % 10}"
        ax.fill_between(a[order], lo, hi, color=colour, alpha=0.25, lw=0)
        ax.plot(a[order], med, color=colour, lw=1.2, marker="o", ms=3, label=f"root {k}")
    ax.set(xlabel="gimbal angle α (deg)", ylabel=f"free-free frequency × {cfg.frequency_scale:g} (Hz)",
           title=f"{model}: median and 5–95 % band of each converged free-free root")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, format="png", **SAVE)


def _sobol_bars(sobol: pd.DataFrame, outputs: list, path) -> None:
    shown = [o for o in outputs if o in set(sobol["output"])]
    fig = Figure(figsize=(4.0 * 3, 2.8 * max(1, (len(shown) + 2) // 3)))
    for i, name in enumerate(shown):
        ax = fig.add_subplot(max(1, (len(shown) + 2) // 3), 3, i + 1)
        r = sobol[sobol["output"] == name]
        x = np.arange(len(r))
        ax.bar(x - 0.2, r["S1"], 0.4, yerr=r["S1_conf"], label="S1", color="C0")
        ax.bar(x + 0.2, r["ST"], 0.4, yerr=r["ST_conf"], label="ST", color="C1")
        ax.set_xticks(x, r["input"], rotation=45, fontsize=7, ha="right")
        ax.set_ylim(-0.05, 1.05)
        ax.set_title(name, fontsize=8)
        if i == 0:
            ax.legend(fontsize=7)
    if not shown:
        fig.text(0.5, 0.5, "no output with Sobol indices", ha="center")
    fig.suptitle("Sobol indices (first order S1, total ST; bars: 95 % half-widths)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, format="png", **SAVE)


def _control_markdown(cfg: UQConfig, table: pd.DataFrame, summary: pd.DataFrame) -> list:
    """uq.md's lines on the loop: the probability of an unstable loop at the sample's gain, and of
    a free-free root below the control bandwidth, each with its Wilson interval."""
    ok = table[table["status"] == "ok"]
    s = summary.set_index("output")
    pct = f"{100 * CONFIDENCE:g} %"
    out = ["## The loop: stability and bandwidth\n",
           "Probability that the sampled-data loop is unstable at the sample's own gain on some axis (k_crit ≤ k, or "
           f"no stable gain), per model, with its {pct} Wilson interval:\n"]
    rows = []
    for m in cfg.models:
        margins = ok[[margin_column(cfg, m, a) for a in AXES]].to_numpy(float)
        unstable = int(np.sum(~(margins.min(axis=1) > 1.0)))
        lo, hi = wilson_interval(unstable, len(margins))
        rows.append({"model": m, "P(unstable)": unstable / len(margins), "ci_low": lo, "ci_high": hi,
                     "n": len(margins)})
    out.append(md_table(pd.DataFrame(rows), ".4g") + "\n")
    out.append("**Control bandwidth** f_bw (Hz): the largest over the three axes of the PD's gain crossover on the "
               "rigid spacecraft, |k (1/2 + jωτ) / (I_ii(α) ω²)| = 1 with I_ii(α) the sample's inertia about B* "
               "(brm_dyn.control.linear.rigid_body_crossover; the flexible modes and the sample-and-hold left out). "
               "A root *crosses the control bandwidth* when the lowest free-free elastic root at α lies below f_bw(α) "
               "(samples where that root is not converged are left out, n). P is the fraction of samples, with its "
               f"{pct} Wilson interval; `any` is some angle of the study."
               + (" The Wilson intervals take the rows as independent; a Sobol design's rows are correlated in "
                  "blocks of D + 2, so there they are narrower than the truth." if cfg.method == "sobol" else "")
               + "\n")
    rows = []
    for m in cfg.models:
        for a in [*(f"a{x:g}" for x in cfg.alpha_deg), "any"]:
            r = s.loc[f"below_bandwidth_{m}_{a}"]
            bw = s.loc[f"bandwidth_{m}_{a}_hz", "q50"] if a != "any" else np.nan
            f1 = s.loc[f"freefree_{m}_{a}_r1_hz", "q50"] if a != "any" else np.nan
            rows.append({"model": m, "alpha_deg": a[1:] if a != "any" else "any", "P(f1 < f_bw)": r["mean"],
                         "ci_low": r["mean_ci_low"], "ci_high": r["mean_ci_high"], "n": int(r["n"]),
                         "median f_bw (Hz)": bw, "median f1 (Hz)": f1})
    out.append(md_table(pd.DataFrame(rows), ".4g") + "\n")
    return out


def _markdown(cfg: UQConfig, table, summary, sobol, skipped, files) -> str:
    n_ok = int((table["status"] == "ok").sum())
    failed = table[table["status"] != "ok"]
    per = f" = {cfg.samples} × (D + 2), D = {len(cfg.inputs)}" if cfg.method == "sobol" else ""
    out = ["# Uncertainty and sensitivity study\n",
           f"Method **{cfg.method}**, N = {cfg.samples}, seed = {cfg.seed}: {len(table)} evaluations{per}, "
           f"{n_ok} ok, {len(failed)} failed. Models {', '.join(cfg.models)} on the {cfg.mesh} mesh, n = "
           f"{cfg.n_modes} cantilever modes per body (2n solved for the convergence estimate), free-free roots at "
           f"α = {', '.join(f'{a:g}' for a in cfg.alpha_deg)}° × frequency scale {cfg.frequency_scale:g}. "
           + ("Every sample was solved by the FE (its geometry, ν or attachment stiffness varies)."
              if cfg.needs_fe else "No sample needed an FE solve: one nominal solve per model, E and ρ scaled "
                                   "exactly (ω² ∝ E/ρ, M_AE ∝ √ρ, M_AR ∝ ρ on the same mesh, fem.scaling), the "
                                   "layout placed from each sample's masses.") + "\n",
           "## Uncertain inputs\n",
           md_table(pd.DataFrame([{"input": n, "distribution": d.describe(), "unit": INPUTS[n].unit,
                                   "support": f"[{d.support[0]:.6g}, {d.support[1]:.6g}]",
                                   "meaning": INPUTS[n].meaning} for n, d in cfg.inputs.items()])) + "\n",
           "## Held fixed\n"]
    fixed = [f"{n} = {cfg.nominal(n):g} {INPUTS[n].unit}" for n in INPUTS
             if n not in cfg.inputs and not (n.startswith("E_") and "E" in cfg.inputs)
             and not (n == "attachment_stiffness" and cfg.attachment["kind"] != "elastic")
             and not (n in ("gain", "tau") and cfg.controller is None)]
    attachment = ("the base face clamped to A" if cfg.attachment["kind"] == "base" else
                  "an elastic side patch " + ", ".join(f"{k} = {v:g}" for k, v in cfg.attachment.items() if k != "kind"))
    out.append("; ".join(fixed) + f". Attachment: {attachment}. Layout: both CMs on t1, B* at the origin. "
               + ("No controller evaluated." if cfg.controller is None else
                  f"Controller: sample period {cfg.controller['sample_period']:g} s, no compensator, "
                  f"{cfg.controller['control_modes']} modes per body in the linear model, critical gains at α = 0 "
                  f"on every model (each axis in turn, the other two at {REFERENCE_GAIN:g} N·m).") + "\n")
    out += ["## Leading outputs\n",
            "Mean, standard deviation, 5/50/95 % quantiles over the finite values (n), and 95 % bootstrap intervals of the "
            "mean (i.i.d. resampling; all outputs in `uq_summary.csv`, their convergence with N in "
            "`uq_convergence.csv`). Free-free roots are counted only where converged (stated error ≤ 0.5 %, "
            "n vs 2n modes); a critical gain is empty (NaN) where no gain in [1e3, 1e11] N·m is stable.\n",
            md_table(summary[summary["output"].isin(leading_outputs(cfg))][["output", "n", "mean", "std", "q05", "q50",
                                                                          "q95", "mean_ci_low", "mean_ci_high"]],
                     ".5g") + "\n"]
    if cfg.controller is not None and n_ok:
        out += _control_markdown(cfg, table, summary)
    if sobol is not None:
        out.append("## Sobol indices\n")
        top = sobol.loc[sobol.groupby("output")["ST"].idxmax()] if len(sobol) else sobol
        out.append("Largest total index per output (all in `uq_sobol.csv`, bars in `uq_sobol.png`):\n")
        out.append(md_table(top[top["output"].isin(leading_outputs(cfg))], ".3g") + "\n")
        if skipped:
            out.append(f"{len(skipped)} outputs have no indices (the estimator needs a finite value in every row, and "
                       "a varying output): " + "; ".join(f"{k}: {v}" for k, v in list(skipped.items())[:8])
                       + (" …" if len(skipped) > 8 else "") + "\n")
    if len(failed):
        counts = failed["reason"].value_counts()
        out.append("## Failed samples\n")
        out.append("\n".join(f"- {n} × {reason}" for reason, n in counts.head(10).items()) + "\n")
    out.append("Files: " + ", ".join(f"`{f}`" for f in files) + ".\n")
    return "\n".join(out)


def write_outputs(out_dir, cfg: UQConfig, table: pd.DataFrame, summary: pd.DataFrame, convergence: pd.DataFrame,
                  sobol: pd.DataFrame | None = None, skipped: dict | None = None) -> list:
    """Write the study's files (module docstring) into ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    names = []
    with staged_files(out_dir) as stage:
        def put(name, data=None, writer=None):
            stage(name, data, writer)
            names.append(name)

        put("uq_samples.csv", table.to_csv(index=False, lineterminator="\n").encode())
        put("uq_summary.csv", summary.to_csv(index=False, lineterminator="\n").encode())
        put("uq_convergence.csv", convergence.to_csv(index=False, lineterminator="\n").encode())
        if sobol is not None:
            put("uq_sobol.csv", sobol.to_csv(index=False, lineterminator="\n").encode())
        put("uq_hist.png", writer=lambda tmp: _histograms(table, leading_outputs(cfg), tmp))
        for m in cfg.models:
            put(f"uq_band_{m}.png", writer=lambda tmp, m=m: _band(summary, cfg, m, tmp))
        if sobol is not None:
            put("uq_sobol.png", writer=lambda tmp: _sobol_bars(sobol, leading_outputs(cfg), tmp))
        put("uq.md", _markdown(cfg, table, summary, sobol, skipped or {}, names + ["uq.md"]).encode())
    return [out_dir / n for n in names]
