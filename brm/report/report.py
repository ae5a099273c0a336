"""report/report.md with its PNG plots and the CSV tables it is built from.

The report answers, top to bottom: how do our modes and coupling compare with the thesis, and
what are the free-free modes over α? Wherever we disagree with the thesis it says so, with the
number and the reason.

Each section is one function ``section(inputs: ReportInputs, report_dir: Path) -> str`` that
writes its own CSV and PNG files into ``report_dir`` and returns its Markdown; every number in
its prose is computed from ``inputs`` or quoted from ``brm_kernel.thesis``. A section heading
``## Title`` is numbered in order by :func:`write`. Adding a section is one entry in
:data:`SECTIONS` (the function may live in its own module under ``brm.report/``).
"""

import io
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from brm_dyn.freefree.thesis_case import figure11_about_b_star
from brm.report import plots, tables
from brm.report.attachment_section import attachment_fit_section
from brm.report.control_section import control_structure_interaction
from brm.report.freefree_output import plot_frequencies, write_frequency_csv
from brm.report.inputs import ReportInputs
from brm.report.markdown import count_words, md_table, write_table_csv
from brm.report.uq_section import uq_section
from brm.studies.truth import free_free_truth_section
from fem.attachment import region_extent
from modal_data import degenerate_groups
from brm_kernel.thesis import FIGURE11, FIGURE12_NASTRAN_HZ, FIGURE17_ZERO_ROWS
from modal_data.thesis_sets import thesis_modal_sets

BODY_PARAMETERS = {"inner_diameter": "inner_diameter_m", "outer_diameter": "outer_diameter_m",
                   "length": "length_m", "youngs_modulus": "youngs_modulus_pa",
                   "poisson_ratio": "poisson_ratio", "density": "density_kg_m3"}


def _is_figure11(modal_set) -> bool:
    """True when the set's geometry and material are Figure 11's for its body."""
    given = {**modal_set.geometry, **modal_set.material}
    p = FIGURE11[modal_set.body]
    return all(given.get(k) == getattr(p, attr) for k, attr in BODY_PARAMETERS.items())


def torsion_closed_form_hz(modal_set) -> float:
    """First torsion frequency (Hz) of a clamped-free uniform tube, f = (1/4L)√(G/ρ), from the
    set's geometry and material (G = E / 2(1 + ν))."""
    m = modal_set.material
    g = m["youngs_modulus"] / (2.0 * (1.0 + m["poisson_ratio"]))
    return float(np.sqrt(g / m["density"]) / (4.0 * modal_set.geometry["length"]))


def run_summary(inp: ReportInputs, d: Path) -> str:
    cfg = inp.cfg
    out = ["# BRM telescopes: our cantilever modes, coupling and free-free modes against the thesis\n",
           f"Run: models {', '.join(inp.models)}; mesh level `{cfg.mesh}`; attachment `{cfg.attachment['kind']}`; "
           f"{cfg.n_modes} modes per body; {cfg.alpha_points} gimbal angles on [0, π]; "
           f"frequency scale S = {cfg.frequency_scale:g}. SI units; DOF order (tx, ty, tz, rx, ry, rz) in the body "
           "frame (t3 along the telescope axis, base face z = 0). Modal sets are in `../modal/`.\n"]
    if cfg.frequency_scale != 1.0:
        out.append(f"**Frequency scale.** Every modal ω fed to the dynamics (free-free sweep) was multiplied by "
                   f"S = {cfg.frequency_scale:g}, the thesis's 'flexibility factor' (it used "
                   f"{tables.THESIS_FLEXIBILITY_FACTOR:g} for Figure 13). S changes nothing else: shapes, couplings "
                   "and masses are as computed, and the modal files, the Figure 12 comparison and the coupling "
                   "table hold the unscaled FE values.\n")
    return "\n".join(out)


def cantilever_vs_nastran(inp: ReportInputs, d: Path) -> str:
    sets, models, cfg = inp.sets, inp.models, inp.cfg
    nastran = tables.modes_vs_nastran(sets)
    write_table_csv(nastran, d / "modes_vs_nastran.csv")
    t1, r1 = sets[("transmitter", models[0])], sets[("receiver", models[0])]
    mass = {b: s.M_AR[0, 0] for b, s in (("transmitter", t1), ("receiver", r1))}
    diff = {b: 100 * (mass[b] / FIGURE11[b].mass_kg - 1) for b in mass}
    rho = {b: s.material["density"] for b, s in (("transmitter", t1), ("receiver", r1))}
    figure11 = all(_is_figure11(s) for s in sets.values())
    bodies = "Bodies from Figure 11" if figure11 else "Bodies from Figure 11 with the run's overrides"
    out = ["## Cantilever modes against NASTRAN (Figure 12)\n",
           f"{bodies}; our computed masses are {mass['transmitter']:.2f} kg and {mass['receiver']:.2f} kg against the "
           f"printed {FIGURE11['transmitter'].mass_kg} / {FIGURE11['receiver'].mass_kg} kg (ours is the exact "
           f"annulus volume × ρ with ρ = {rho['transmitter']:g} / {rho['receiver']:g} kg/m³, "
           f"{diff['transmitter']:+.3f} % / {diff['receiver']:+.3f} % against the printed masses, which are not "
           "used).\n"]
    first = nastran[nastran["mode"] <= 5].pivot_table(index=["body", "mode"], columns="model", values="ours_hz")
    first = first.reset_index().sort_values(["body", "mode"], ascending=[False, True])
    first["figure12_hz"] = [FIGURE12_NASTRAN_HZ[b][k - 1] for b, k in zip(first["body"], first["mode"])]
    counts = f" (explicit counts {cfg.meshes})" if cfg.meshes else ""
    out.append(f"First five modes (Hz), each model on its `{cfg.mesh}` mesh{counts}:\n")
    out.append(md_table(first, ".4f") + "\n")
    f12 = FIGURE12_NASTRAN_HZ
    if cfg.attachment["kind"] == "base":
        tx = {m: sets[("transmitter", m)] for m in models}
        pairs = ", ".join(f"{m} {s.frequencies_hz[0]:.2f} Hz" for m, s in tx.items())
        degenerate = all(len(degenerate_groups(s.frequencies_hz)[0]) == 2 for s in tx.values())
        torsion = {m: s.frequencies_hz[list(s.mode_types).index("torsion")] for m, s in tx.items()
                   if "torsion" in s.mode_types}
        ratio = r1.frequencies_hz[0] / t1.frequencies_hz[0]
        pair_words = ("every model gives a *degenerate* first bending pair" if degenerate else
                      "the models give a first bending pair that is not degenerate in every model")
        bc = ("material and geometry are Figure 11's, the boundary condition is not" if figure11 else
              "the bodies differ from Figure 11 (the run's overrides), so this ratio is not Figure 11's")
        out.append(
            f"**We disagree with Figure 12.** With the base face clamped, {pair_words} ({pairs} for the "
            f"transmitter), where NASTRAN lists {f12['transmitter'][0]:.2f} and {f12['transmitter'][1]:.2f} Hz, a "
            f"split pair, then {f12['transmitter'][2]:.2f} Hz; our torsion ("
            + ", ".join(f"{m} {f:.2f} Hz" for m, f in torsion.items())
            + f") sits at the closed form (1/4L)√(G/ρ) = {torsion_closed_form_hz(t1):.2f} Hz. An axisymmetric tube "
            "on an axisymmetric clamp cannot split its bending pair, so the thesis's NASTRAN model was not clamped "
            f"this way. Our receiver/transmitter first-mode ratio is {ratio:.4f}; √(ρ_τ/ρ_ρ) = "
            f"√({rho['transmitter']:g}/{rho['receiver']:g}) = {np.sqrt(rho['transmitter'] / rho['receiver']):.4f} "
            f"(Figure 12's first-mode ratio {f12['receiver'][0] / f12['transmitter'][0]:.4f}): {bc}. Full table: "
            f"`modes_vs_nastran.csv` (with Figure 13 = ours × {tables.THESIS_FLEXIBILITY_FACTOR:g}).\n")
    else:
        extents = {m: region_extent(s.shapes, np.asarray(s.attachment["region_nodes"]), cfg.attachment["azimuth_deg"])
                   for m, s in ((m, sets[("transmitter", m)]) for m in models)}
        computed = "; ".join(f"{m} {e['n_nodes']} nodes, z {e['z_min_m']:.3f}–{e['z_max_m']:.3f} m, angle "
                             f"{e['angle_min_deg']:.2f}° to {e['angle_max_deg']:.2f}°" for m, e in extents.items())
        out.append(f"Attachment: the side patch {cfg.attachment}, every mesh built with rings and meridians on its "
                   f"edges, so that each model clamps that rectangle; the clamped nodes as computed (transmitter, "
                   f"`{cfg.mesh}` meshes): {computed}. A side clamp splits the bending pair, as in "
                   "Figure 12. The beam has no wall: its 'patch' clamps the beam nodes inside the patch's axial "
                   "extent, which makes two short cantilevers — its numbers are not comparable here. Full table: "
                   "`modes_vs_nastran.csv`.\n")
    return "\n".join(out)


def model_form_and_convergence(inp: ReportInputs, d: Path) -> str:
    sets, convergence = inp.sets, inp.convergence
    model_form = tables.model_form(sets)
    captured = tables.effective_mass_captured(sets)
    for name, df in (("convergence", convergence), ("model_form_vs_solid", model_form),
                     ("effective_mass_captured", captured)):
        if df is not None:
            write_table_csv(df, d / f"{name}.csv")
    _write_figure(inp, d, "mode_shapes_transmitter.png")
    out = ["## Model-form differences and mesh convergence\n"]
    if not model_form.empty:
        mf = model_form[model_form["body"] == "transmitter"].pivot_table(
            index="mode", columns="model", values="diff_vs_solid_pct", sort=False).reset_index()
        out += ["Transmitter, % difference against the hex20 solid's mode of the same type and order (the solid "
                "is the reference model; the beam has no ovalling modes). Model-form differences, not errors:\n",
                md_table(mf, "+.3f") + "\n"]
    if convergence is None:
        out.append("Convergence: " + inp.skipped_note("convergence"))
    elif convergence.empty:
        out.append("Convergence: run at `--mesh default` or `--mesh fine` for the level-to-level table "
                   "(`bench/refinement_study.py` prints the full ladder).\n")
    else:
        n = count_words(int(convergence["distinct_mode"].max()))
        out += [f"Convergence (transmitter): change of the first {n} distinct frequencies from the next coarser "
                f"level to `{inp.cfg.mesh}` (max {convergence['change_pct'].abs().max():.3f} %):\n",
                md_table(convergence, ".5g") + "\n"]
    out += ["Effective mass captured by the run's modes (fraction of M_AR's diagonal about A; the rest sits in "
            "higher modes and in the attachment region itself):\n",
            md_table(captured, ".4f") + "\n",
            "![mode shapes](mode_shapes_transmitter.png)\n"]
    return "\n".join(out)


def coupling_vs_figure14(inp: ReportInputs, d: Path) -> str:
    coupling_df = tables.coupling(inp.coupling)
    write_table_csv(coupling_df, d / "coupling_vs_thesis.csv")
    _write_figure(inp, d, "coupling_bars.png")
    per_body = coupling_df[coupling_df["body"] != "spacecraft"]
    n_modes = count_words(int(per_body["mode"].max()))
    first = next(iter(inp.coupling.values()))
    figure14_first = float(np.linalg.norm(first.thesis_M_AEO[0]))
    sc = coupling_df[coupling_df["body"] == "spacecraft"].iloc[0]
    m1 = per_body[per_body["mode"] == 1]["row_norm_ratio_fe_over_thesis"]
    types = [inp.sets[(r.body, r.model)].mode_types[int(r.mode) - 1] for r in per_body.itertuples()]
    ovalling = per_body[[t == "shell" for t in types]]["row_norm_ratio_fe_over_thesis"]
    oval = ""
    if len(ovalling):
        amount = "not at all" if ovalling.max() < 1e-12 else "weakly"
        oval = (f", and the n = 2 ovalling modes couple {amount} (ratio at most {ovalling.max():.1e}), where "
                "Figure 14 couples every mode")
    out = ["## Rigid-elastic coupling against Figure 14\n",
           "Figure 14 was chosen by hand; ours is Eq 13, M_AE = Φ_Eᵀ M_II Φ_R + Φ_Eᵀ M_IA, transformed to B* by "
           f"Eq 16 (first {n_modes} modes, rotation columns, α = 0). The physical bound: Σ_k M_AEO,kᵀ M_AEO,k ≤ "
           "M_ARO,rot, reported as the largest eigenvalue of Σ·M_ARO,rot⁻¹ (≤ 1 physical).\n",
           md_table(per_body.groupby(["model", "body"], as_index=False)[
               ["row_norm_ratio_fe_over_thesis", "fe_bound_ratio", "thesis_bound_ratio"]].max(), ".4g") + "\n",
           f"**We disagree with Figure 14.** Our first-mode coupling is {m1.min():.3g}–{m1.max():.3g} of Figure "
           f"14's {figure14_first:g} kg·m² (all models and bodies){oval}. Every FE set satisfies the bound "
           f"(spacecraft ratio {sc['fe_bound_ratio']:.3f} for {sc['model']}); Figure 14 violates it by a factor "
           f"{sc['thesis_bound_ratio']:.3g} for the spacecraft (Figure 11 inertia about B*): its coupling implies "
           "a modal inertia that many times what the bodies have. Full table: `coupling_vs_thesis.csv`.\n",
           "![coupling](coupling_bars.png)\n"]
    return "\n".join(out)


def figure17_reproduced(inp: ReportInputs, d: Path) -> str:
    fig17 = inp.fig17
    fig17_df = tables.figure17(fig17["with"], fig17["without"])
    write_table_csv(fig17_df, d / "figure17.csv")
    real = fig17_df[~fig17_df["imaginary"]]
    n_imag = int(fig17_df["imaginary"].sum())
    thesis = thesis_modal_sets()
    modal_inertia = sum(s.M_AE.T @ s.M_AE for s in thesis.values())
    I_tau, J_rho = figure11_about_b_star()
    i_s = np.linalg.eigvalsh(I_tau + J_rho)[-1]
    out = ["## Figure 17 reproduced from the thesis's own numbers\n",
           "The thesis modal set (Figure 17 single-body ω, Figure 14 M_AEO shared by both bodies, rotations only "
           "at B*), Eq 24–25, α = 0:\n",
           md_table(fig17_df, ".4f") + "\n",
           f"With coupling we get {count_words(len(real))} real roots within "
           f"{np.abs(real['diff_with_rad_s'].astype(float)).max():.4f} rad/s of the thesis and "
           f"**{count_words(n_imag)} imaginary roots**, where the thesis prints {count_words(FIGURE17_ZERO_ROWS)} "
           f"'0' rows: those are not rigid-body modes (the {count_words(fig17['with'].n_rigid)} rigid rotations "
           "are separate exact zeros, omitted in both). Figure 14 implies an effective modal inertia "
           f"Σ M_AEOᵀM_AEO of {np.linalg.eigvalsh(modal_inertia)[-1]:.1e} kg·m² (largest eigenvalue), against "
           f"the spacecraft's own {i_s:.1e} kg·m² (largest principal inertia about B*, α = 0), so the Eq 24 mass "
           f"matrix is indefinite ({int(fig17['with'].n_negative_m_eigenvalues[0])} negative eigenvalues, "
           f"smallest {float(fig17['with'].min_m_eigenvalue[0]):.4g}) and Eq 25 has λ < 0. Without coupling the "
           f"{count_words(len(fig17_df))} single-body values come back to "
           f"{np.abs(fig17_df['diff_without_rad_s']).max():.1e} rad/s. The {count_words(len(real))} real roots "
           f"move by at most {inp.sensitivity.max_change_rad_s:.4f} rad/s with the rigid inertia used:\n",
           "```\n" + inp.sensitivity.report() + "\n```\n"]
    return "\n".join(out)


def free_free_over_alpha(inp: ReportInputs, d: Path) -> str:
    sets, scale = inp.sets, inp.cfg.frequency_scale
    for m, r in inp.freefree.items():
        write_frequency_csv(r, d / f"freefree_{m}.csv")
        _write_figure(inp, d, f"freefree_{m}.png")
    n_rigid = next(iter(inp.freefree.values())).n_rigid
    rows = []
    for m, r in inp.freefree.items():
        f = r.frequencies_hz
        rows.append({"model": m, "M_positive_definite_all_alpha": bool(r.m_positive_definite.all()),
                     "unstable_roots": int(r.unstable.sum()),
                     "f1_min_hz": float(f[:, 0].real.min()), "f1_max_hz": float(f[:, 0].real.max()),
                     "f_last_min_hz": float(f[:, -1].real.min()), "f_last_max_hz": float(f[:, -1].real.max()),
                     "cantilever_f1_transmitter_hz": float(sets[("transmitter", m)].frequencies_hz[0]) * scale,
                     "cantilever_f1_receiver_hz": float(sets[("receiver", m)].frequencies_hz[0]) * scale})
        if m in inp.truth:
            rows[-1].update(converged_roots=len(inp.truth[m].converged_roots),
                            trusted_up_to_hz=inp.truth[m].trusted_up_to_hz * scale)
    out = ["## Free-free modes of the spacecraft over the gimbal angle α\n",
           f"Eq 24–25 with {n_rigid} rigid DOF at B* (rigid modes left out), the FE modal sets and the layout "
           f"`{Path(inp.layout.source).name}`. These are free-free modes *with a rigid interface* at each A: the "
           "true free-free tube can oval at its base, so its ovalling modes would lie lower.\n",
           md_table(pd.DataFrame(rows), ".4f") + "\n"]
    if inp.truth:
        out.append("f_last is the highest root of the synthesis and is not converged; which roots are, and up to "
                   "which frequency the curves can be trusted, is the next section's subject.\n")
    out += [f"![free-free {m}](freefree_{m}.png)\n" for m in inp.freefree]
    return "\n".join(out)


def calculix_crosscheck(inp: ReportInputs, d: Path) -> str:
    calculix = inp.calculix
    out = ["## CalculiX cross-check of the solid\n"]
    if inp.skipped_note("calculix"):
        return "\n".join(out + [inp.skipped_note("calculix")])
    if calculix is None:
        out.append("Not run: it needs the solid model and CalculiX's `ccx` on the PATH "
                   "(`apt-get install calculix-ccx`).\n")
        return "\n".join(out)
    write_table_csv(calculix, d / "calculix_crosscheck.csv")
    a = calculix.attrs
    cols = ["modes", "type", "ours_hz", "ccx_hz", "freq_rel_diff", "ccx_tx", "M_AE_tx", "interface_tx",
            "ccx_rz", "M_AE_rz", "interface_rz"]
    out += [f"The transmitter solid ({a['n_dof']} DOF) was written as a CalculiX deck (C3D20, the same nodes, "
            "material and attachment: DOF 1–3 of the region nodes fixed) and solved by `ccx`. Frequencies agree to "
            f"{a['max_freq_rel_diff']:.2e} relative and CalculiX's participation factors (Φ_Eᵀ M r over the free "
            "DOF, rotations about the global origin) agree with ours computed the same way to "
            f"{a['max_participation_rel_diff']:.2e} (degenerate pairs compared by their sums of squares).\n",
            "CalculiX's factor is *not* our M_AE: Eq 13 adds the interface term Φ_Eᵀ M_IA, the consistent-mass "
            "coupling between interior DOF and the attachment region, which CalculiX drops with the fixed nodes' "
            f"mass. Here that term is at most {100 * a['interface_over_M_AE_max']:.3f} % of M_AE, and the "
            f"attachment region holds {100 * a['region_mass_fraction']:.2f} % of the body's mass (M_AA), which "
            "is in M_AR but in no modal participation. Per group (√Σ² per direction):\n",
            md_table(calculix[cols], ".6g") + "\n"]
    return "\n".join(out)


def self_checks(inp: ReportInputs, d: Path) -> str:
    checks = inp.checks
    write_table_csv(checks, d / "checks.csv")
    n_fail = int((checks["status"] == "FAIL").sum())
    return "\n".join(["## Self-checks\n", f"{len(checks)} checks, {n_fail} failed (`checks.csv`).\n",
                      md_table(checks, ".3g") + "\n"])


def wall_time(inp: ReportInputs, d: Path) -> str:
    out = ["## Wall time\n", "```\n" + tables.timing_summary(inp.times) + "\n```\n"]
    if inp.cache_notes:
        out.append("Study cache (`OUT/.cache/`, keyed by the code, the configuration and the modal sets' "
                   "checksums; `--no-cache` recomputes):\n")
        out += [f"- {study}: {note}" for study, note in inp.cache_notes.items()] + [""]
    return "\n".join(out)


def figures(inp: ReportInputs) -> dict:
    """{file name: draw(path or binary file)} of the report's PNG figures. Each is drawn from the
    sets, the coupling, the α sweep and the truth alone — the main process's own results — so
    the pipeline can draw them while it waits for its workers (:func:`draw_ahead`)."""
    scale = inp.cfg.frequency_scale
    shape_model = next(m for m in ("solid", "shell", "beam") if m in inp.models)
    out = {"mode_shapes_transmitter.png": partial(plots.mode_shapes, inp.sets[("transmitter", shape_model)]),
           "coupling_bars.png": partial(plots.coupling_bars, inp.coupling)}
    for m, r in inp.freefree.items():
        title = f"Free-free ({m}, rigid interface, S = {scale:g})"
        if m in inp.truth:  # by tracked mode, converged roots only in colour
            t = inp.truth[m]
            out[f"freefree_{m}.png"] = partial(plots.tracked_frequencies, np.degrees(t.alpha_rad), t.hz * scale,
                                               t.ids, t.labels, t.trusted, title=title)
        else:
            out[f"freefree_{m}.png"] = partial(plot_frequencies, r, title=title, reference_hz={
                f"cantilever {b}": inp.sets[(b, m)].frequencies_hz * scale for b in ("transmitter", "receiver")})
    return out


def draw_ahead(inp: ReportInputs) -> dict:
    """{file name: PNG bytes} of every figure of :func:`figures`, for ``inp.figures``."""
    out = {}
    for name, draw in figures(inp).items():
        buffer = io.BytesIO()
        draw(buffer)
        out[name] = buffer.getvalue()
    return out


def _write_figure(inp: ReportInputs, d: Path, name: str) -> None:
    """Figure ``name`` into ``d``: the bytes drawn ahead where ``inp.figures`` has them, else drawn now."""
    if name in inp.figures:
        (d / name).write_bytes(inp.figures[name])
    else:
        figures(inp)[name](d / name)


# The report, top to bottom. A new section: one function as above, one entry here.
SECTIONS = (run_summary, cantilever_vs_nastran, attachment_fit_section, model_form_and_convergence,
            coupling_vs_figure14, figure17_reproduced, free_free_over_alpha, free_free_truth_section,
            calculix_crosscheck, control_structure_interaction, uq_section, self_checks, wall_time)


def write(report_dir: Path, inputs: ReportInputs) -> Path:
    """Write the report.

    Parameters
    ----------
    report_dir : an existing directory; each section writes its CSV and PNG files there.
    inputs : the run's results (:class:`~brm.report.inputs.ReportInputs`).

    Returns
    -------
    Path of ``report.md``: the Markdown of every section of :data:`SECTIONS` that applies to the run
    (one returning "" does not), in order, ``## ``
    headings numbered."""
    d = Path(report_dir)
    parts, number = [], 0
    for section in SECTIONS:
        text = section(inputs, d)
        if not text:  # a section that does not apply to this run (e.g. uq without a [uq] table)
            continue
        if text.startswith("## "):
            number += 1
            text = f"## {number}. {text[3:]}"
        parts.append(text)
    path = d / "report.md"
    path.write_text("\n".join(parts))
    return path
