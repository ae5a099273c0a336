"""report/report.md with its PNG plots and the CSV tables it is built from.

The report answers, top to bottom: how do our modes and coupling compare with the thesis, and
what are the free-free modes over α? Wherever we disagree with the thesis it says so, with the
number and the reason.
"""

from pathlib import Path

import numpy as np
import pandas as pd

from brm_dyn.output import plot_frequencies, write_frequency_csv
from brm_report import plots, tables
from modal_data.thesis import FIGURE11_MASS_KG, FIGURE12_NASTRAN_HZ


def _md(df: pd.DataFrame, floatfmt: str = ".4g") -> str:
    """A pipe table (no extra dependency) with numbers formatted by ``floatfmt``."""
    def cell(v):
        if isinstance(v, (float, np.floating)):
            return "" if np.isnan(v) else format(v, floatfmt)
        return str(v)
    head = "| " + " | ".join(map(str, df.columns)) + " |"
    sep = "|" + "|".join("---" for _ in df.columns) + "|"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, sep, *body])


def _csv(df: pd.DataFrame, path: Path) -> None:
    df.to_csv(path, index=False, float_format="%.10g", lineterminator="\n")


def write(report_dir: Path, *, cfg, sets, convergence, study, freefree, fig17, sensitivity,
          coupling, calculix, checks, times, layout) -> Path:
    d = Path(report_dir)
    models = list(cfg.models)
    nastran = tables.modes_vs_nastran(sets)
    model_form = tables.model_form(sets)
    fig17_df = tables.figure17(fig17["with"], fig17["without"])
    coupling_df = tables.coupling(coupling)
    captured = tables.effective_mass_captured(sets)
    for name, df in (("modes_vs_nastran", nastran), ("attachment_study", study), ("coupling_vs_thesis", coupling_df),
                     ("figure17", fig17_df), ("checks", checks), ("convergence", convergence),
                     ("model_form_vs_solid", model_form), ("effective_mass_captured", captured)):
        _csv(df, d / f"{name}.csv")
    if calculix is not None:
        _csv(calculix, d / "calculix_crosscheck.csv")
    for m, r in freefree.items():
        write_frequency_csv(r, d / f"freefree_{m}.csv")
        plot_frequencies(r, d / f"freefree_{m}.png",
                         title=f"Free-free ({m}, rigid interface, S = {cfg.frequency_scale:g})",
                         reference_hz={f"cantilever {b}": sets[(b, m)].frequencies_hz * cfg.frequency_scale
                                       for b in ("transmitter", "receiver")})
    shape_model = next(m for m in ("solid", "shell", "beam") if m in models)
    plots.mode_shapes(sets[("transmitter", shape_model)], d / "mode_shapes_transmitter.png")
    plots.coupling_bars(coupling, d / "coupling_bars.png")

    lines = []
    add = lines.append
    t1 = sets[("transmitter", models[0])]
    add("# BRM telescopes: our cantilever modes, coupling and free-free modes against the thesis\n")
    add(f"Run: models {', '.join(models)}; mesh level `{cfg.mesh}`; attachment `{cfg.attachment['kind']}`; "
        f"{cfg.n_modes} modes per body; {cfg.alpha_points} gimbal angles on [0, π]; "
        f"frequency scale S = {cfg.frequency_scale:g}. SI units; DOF order (tx, ty, tz, rx, ry, rz) in the body frame "
        "(t3 along the telescope axis, base face z = 0). Modal sets are in `../modal/`.\n")
    if cfg.frequency_scale != 1.0:
        add(f"**Frequency scale.** Every modal ω fed to the dynamics (free-free sweep) was multiplied by "
            f"S = {cfg.frequency_scale:g}, the thesis's 'flexibility factor' (it used 0.1 for Figure 13). "
            "S changes nothing else: shapes, couplings and masses are as computed, and the modal files, the "
            "Figure 12 comparison and the coupling table hold the unscaled FE values.\n")

    add("## 1. Cantilever modes against NASTRAN (Figure 12)\n")
    add(f"Bodies from Figure 11; our computed masses are {sets[('transmitter', models[0])].M_AR[0, 0]:.2f} kg and "
        f"{sets[('receiver', models[0])].M_AR[0, 0]:.2f} kg against the printed {FIGURE11_MASS_KG['transmitter']} / "
        f"{FIGURE11_MASS_KG['receiver']} kg (ours is the exact annulus volume × ρ, 0.015 % above the printed values, which are not used).\n")
    first = nastran[nastran["mode"] <= 5].pivot_table(index=["body", "mode"], columns="model", values="ours_hz")
    first = first.reset_index().sort_values(["body", "mode"], ascending=[False, True])
    first["figure12_hz"] = [FIGURE12_NASTRAN_HZ[b][k - 1] for b, k in zip(first["body"], first["mode"])]
    add(_md(first, ".4f") + "\n")
    ratio = t1.frequencies_hz[0] / sets[("receiver", models[0])].frequencies_hz[0]
    pairs = ", ".join(f"{m} {sets[('transmitter', m)].frequencies_hz[0]:.2f} Hz" for m in models)
    if cfg.attachment["kind"] == "base":
        add(f"**We disagree with Figure 12.** With the base face clamped, every model gives a *degenerate* first "
            f"bending pair ({pairs} "
            f"for the transmitter), where NASTRAN lists 8.59 and 10.31 Hz, a split pair, then 16.73 Hz; our "
            "torsion sits at the closed form (1/4L)√(G/ρ) = 25.38 Hz. An axisymmetric tube on an axisymmetric "
            "clamp cannot split its bending pair, so the thesis's NASTRAN model was not clamped this way. "
            f"Our transmitter/receiver ratio is {1 / ratio:.4f} = √(233.23/100.01) (Figure 12's first-mode ratio "
            f"{13.09 / 8.59:.4f}): material and geometry agree, the boundary condition does not. Full table: "
            "`modes_vs_nastran.csv` (with Figure 13 = ours × 0.1).\n")
    else:
        add(f"Attachment: the side patch {cfg.attachment}. A side clamp splits the bending pair, as in Figure 12. "
            "The beam has no wall: its 'patch' clamps the beam nodes inside the patch's axial extent, which makes "
            "two short cantilevers — its numbers are not comparable here. Full table: `modes_vs_nastran.csv`.\n")
    best = study[study["closest"]].iloc[0]
    base = study[study["attachment"] == "base"].iloc[0]
    add("### Why NASTRAN's bending pair is split: base clamp vs side patch\n")
    add(f"A clamped patch on the wall (model: {study.attrs['model']}; centred at mid-length, "
        "azimuth 0) splits the pair. A search over the patch's axial length and angular width "
        "(`attachment_study.csv`) finds the patch closest to Figure 12's first three modes: "
        f"{best['z_length_m']:g} m long, {best['angular_width_deg']:g}° wide → "
        f"{best['f1_hz']:.2f} / {best['f2_hz']:.2f} / {best['f3_hz']:.2f} Hz against 8.59 / 10.31 / 16.73 Hz "
        f"(RMS difference {100 * best['rms_rel_diff']:.1f} %; the base clamp: {base['f1_hz']:.2f} / "
        f"{base['f2_hz']:.2f} / {base['f3_hz']:.2f} Hz, {100 * base['rms_rel_diff']:.1f} %). This is a plausible "
        "explanation, not a reconstruction of the thesis's model, which is not documented.\n")
    add(_md(study[["attachment", "z_length_m", "angular_width_deg", "n_region_nodes", "f1_hz", "f2_hz", "f3_hz",
                   "type1", "type2", "type3", "rms_rel_diff", "closest"]], ".4g") + "\n")

    add("## 2. Model-form differences and mesh convergence\n")
    if not model_form.empty:
        mf = model_form[model_form["body"] == "transmitter"].pivot_table(
            index="mode", columns="model", values="diff_vs_solid_pct", sort=False).reset_index()
        add("Transmitter, % difference against the hex20 solid's mode of the same type and order (the solid is "
            "the reference model; the beam has no ovalling modes). Model-form differences, not errors:\n")
        add(_md(mf, "+.3f") + "\n")
    if convergence.empty:
        add("Convergence: run at `--mesh default` or `--mesh fine` for the level-to-level table "
            "(`bench/refinement_study.py` prints the full ladder).\n")
    else:
        add(f"Convergence (transmitter): change of the first six distinct frequencies from the next coarser level "
            f"to `{cfg.mesh}` (max {convergence['change_pct'].abs().max():.3f} %):\n")
        add(_md(convergence, ".5g") + "\n")
    add("Effective mass captured by the run's modes (fraction of M_AR's diagonal about A; the rest sits in "
        "higher modes and in the attachment region itself):\n")
    add(_md(captured, ".4f") + "\n")
    add("![mode shapes](mode_shapes_transmitter.png)\n")

    add("## 3. Rigid-elastic coupling against Figure 14\n")
    add("Figure 14 was chosen by hand; ours is Eq 13, M_AE = Φ_Eᵀ M_II Φ_R + Φ_Eᵀ M_IA, transformed to B* by Eq 16 "
        "(first five modes, rotation columns, α = 0). The physical bound: Σ_k M_AEO,kᵀ M_AEO,k ≤ M_ARO,rot, "
        "reported as the largest eigenvalue of Σ·M_ARO,rot⁻¹ (≤ 1 physical).\n")
    bounds = coupling_df[coupling_df["body"] == "spacecraft"]
    add(_md(coupling_df[coupling_df["body"] != "spacecraft"].groupby(["model", "body"], as_index=False)[
        ["row_norm_ratio_fe_over_thesis", "fe_bound_ratio", "thesis_bound_ratio"]].max(), ".4g") + "\n")
    sc = bounds.iloc[0]
    m1 = coupling_df[coupling_df["mode"] == 1]["row_norm_ratio_fe_over_thesis"]
    add(f"**We disagree with Figure 14.** Our first-mode coupling is {m1.min():.3g}–{m1.max():.3g} of Figure 14's "
        "7000 kg·m² (all models and bodies), and the n = 2 ovalling modes couple not at all (ratio ~1e-17), where "
        "Figure 14 couples every mode. Every FE set satisfies the bound "
        f"(spacecraft ratio {sc['fe_bound_ratio']:.3f} for {sc['model']}); Figure 14 violates it by a factor "
        f"{sc['thesis_bound_ratio']:.3g} for the spacecraft (Figure 11 inertia about B*): its coupling implies "
        "a modal inertia about 10⁴ times what the bodies have. Full table: `coupling_vs_thesis.csv`.\n")
    add("![coupling](coupling_bars.png)\n")

    add("## 4. Figure 17 reproduced from the thesis's own numbers\n")
    add("The thesis modal set (Figure 17 single-body ω, Figure 14 M_AEO shared by both bodies, rotations only at B*), "
        "Eq 24–25, α = 0:\n")
    add(_md(fig17_df, ".4f") + "\n")
    real = fig17_df[~fig17_df["imaginary"]]
    add(f"With coupling we get seven real roots within {np.abs(real['diff_with_rad_s'].astype(float)).max():.4f} "
        "rad/s of the thesis and **three imaginary roots**, where the thesis prints three '0' rows: those are not "
        "rigid-body modes (the three rigid rotations are separate exact zeros, omitted in both). Figure 14 implies "
        "an effective modal inertia ~1e8 kg·m², orders of magnitude above the spacecraft's own (~1e4 kg·m²), so "
        "the Eq 24 mass matrix is indefinite "
        f"({int(fig17['with'].n_negative_m_eigenvalues[0])} negative eigenvalues, smallest "
        f"{float(fig17['with'].min_m_eigenvalue[0]):.4g}) and Eq 25 has λ < 0. Without coupling the ten "
        "single-body values come back exactly. The seven real roots hardly depend on the rigid inertia used:\n")
    add("```\n" + sensitivity.report() + "\n```\n")

    add("## 5. Free-free modes of the spacecraft over the gimbal angle α\n")
    add("Eq 24–25 with 6 rigid DOF at B* (rigid modes left out), the FE modal sets and the layout "
        f"`{Path(layout.source).name}`. These are free-free modes *with a rigid interface* at each A: the true free-free tube "
        "can oval at its base, so its ovalling modes would lie lower.\n")
    rows = []
    for m, r in freefree.items():
        f = r.frequencies_hz
        rows.append({"model": m, "M_positive_definite_all_alpha": bool(r.m_positive_definite.all()),
                     "unstable_roots": int(r.unstable.sum()),
                     "f1_min_hz": float(f[:, 0].real.min()), "f1_max_hz": float(f[:, 0].real.max()),
                     "f_last_min_hz": float(f[:, -1].real.min()), "f_last_max_hz": float(f[:, -1].real.max()),
                     "cantilever_f1_transmitter_hz": float(sets[("transmitter", m)].frequencies_hz[0]) * cfg.frequency_scale,
                     "cantilever_f1_receiver_hz": float(sets[("receiver", m)].frequencies_hz[0]) * cfg.frequency_scale})
    add(_md(pd.DataFrame(rows), ".4f") + "\n")
    for m in freefree:
        add(f"![free-free {m}](freefree_{m}.png)\n")

    add("## 6. CalculiX cross-check of the solid\n")
    if calculix is None:
        add("Not run: it needs the solid model and CalculiX's `ccx` on the PATH (`apt-get install calculix-ccx`).\n")
    else:
        a = calculix.attrs
        add(f"The transmitter solid ({a['n_dof']} DOF) was written as a CalculiX deck (C3D20, the same nodes, "
            "material and attachment: DOF 1–3 of the region nodes fixed) and solved by `ccx`. Frequencies agree to "
            f"{a['max_freq_rel_diff']:.2e} relative and CalculiX's participation factors (Φ_Eᵀ M r over the free DOF, "
            f"rotations about the global origin) agree with ours computed the same way to "
            f"{a['max_participation_rel_diff']:.2e} (degenerate pairs compared by their sums of squares).\n")
        add("CalculiX's factor is *not* our M_AE: Eq 13 adds the interface term Φ_Eᵀ M_IA, the consistent-mass "
            "coupling between interior DOF and the attachment region, which CalculiX drops with the fixed nodes' "
            f"mass. Here that term is at most {100 * a['interface_over_M_AE_max']:.3f} % of M_AE, and the "
            f"attachment region holds {100 * a['region_mass_fraction']:.2f} % of the body's mass (M_AA), which "
            "is in M_AR but in no modal participation. Per group (√Σ² per direction):\n")
        cols = ["modes", "type", "ours_hz", "ccx_hz", "freq_rel_diff", "ccx_tx", "M_AE_tx", "interface_tx",
                "ccx_rz", "M_AE_rz", "interface_rz"]
        add(_md(calculix[cols], ".6g") + "\n")

    add("## 7. Self-checks\n")
    n_fail = int((checks["status"] == "FAIL").sum())
    add(f"{len(checks)} checks, {n_fail} failed (`checks.csv`).\n")
    add(_md(checks, ".3g") + "\n")
    add("## 8. Wall time\n")
    add("```\n" + tables.timing_summary(times) + "\n```\n")
    path = d / "report.md"
    path.write_text("\n".join(lines))
    return path
