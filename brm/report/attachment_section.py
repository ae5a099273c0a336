"""Report section 1, second part: which attachment reproduces Figure 12 (the model updating of
:mod:`brm.studies.attachment_fit`), every number with the mesh it was computed on.

Writes ``attachment_fit_modes.csv`` (per mode, fit mesh and its comparison mesh),
``attachment_fit_sensitivity.csv``, ``attachment_fit_starts.csv`` (coarse mesh),
``attachment_fit_prediction.csv`` (modes 6–10, not fitted) and ``attachment_rigid_patch.csv``
(the clamp of the same rectangle with the extent of its selected nodes).
"""

from pathlib import Path

import numpy as np

from brm.studies.attachment_fit import AttachmentFit, N_SPRINGS_FREE, RESIDUAL_TOL, TYPE_WEIGHT, bounds, patch_of
from brm.report.inputs import ReportInputs
from brm.report.markdown import md_table, write_table_csv

TITLE = "### Which attachment reproduces Figure 12? Model updating of a side patch\n"


def _hz(values) -> str:
    return " / ".join(f"{v:.2f}" for v in values)


def _reduced_model(fit: AttachmentFit, level: str) -> str:
    """The paragraph on the reduced objective and its error at the optimum ('' on the full path)."""
    if level not in fit.reduced_work:
        return ""
    work = "; ".join(f"{label}: {n} reduced evaluations, {seconds:.1f} s, basis of {size} vectors from {solves} full "
                     f"solves" for label, (n, seconds, size, solves) in fit.reduced_work.items())
    error = fit.reduced_error
    if not np.isfinite(error):
        verdict = "not checked"
    else:
        verdict = f"{error:.1e}, {'within' if error <= RESIDUAL_TOL else '**above**'} the bound {RESIDUAL_TOL:g}"
    return ("\nThe objective was evaluated on a **reduced model**: Rayleigh–Ritz (`fem.reduced`) on a basis of each "
            f"mesh holding the rigid motions, {N_SPRINGS_FREE} springs-free modes and, from each full solve, its "
            "modes and their static responses to a step of each parameter. Each least-squares run starts from a full "
            "solve and is checked by one where it stops, and is resumed on the enriched basis until every residual "
            f"component agrees with the full solve's to {RESIDUAL_TOL:g} ({work}). The reduced frequencies are upper "
            f"bounds of the full solve's. **The reduced model's error at the optimum** on `{level}` (the largest "
            f"residual component, reduced − full solve; frequencies as a fraction of Figure 12's): {verdict}. The "
            "frequencies, types and RMS reported here are the full solves'; the sensitivity's ends are the reduced "
            "model's.\n")


def attachment_fit_section(inp: ReportInputs, d: Path) -> str:
    fit = inp.attachment
    if inp.skipped_note("attachment-fit"):
        return "\n".join([TITLE, inp.skipped_note("attachment-fit")])
    if fit is None:
        return "\n".join([TITLE, "Not run: the fit uses the hex20 solid, which is not among this run's models "
                                 "(`--models` with `solid`).\n"])
    level, finer = fit.levels
    modes, sens, rigid, extent = fit.modes, fit.sensitivity, fit.rigid, fit.extent
    rigid_table = rigid.merge(extent, on="mesh")
    for name, df in (("attachment_fit_modes", modes), ("attachment_fit_sensitivity", sens),
                     ("attachment_fit_starts", fit.starts), ("attachment_fit_prediction", fit.prediction),
                     ("attachment_rigid_patch", rigid_table)):
        write_table_csv(df, d / f"{name}.csv")
    body = fit.body
    length, wall = body.length, body.youngs_modulus / body.thickness
    x = fit.x
    patch = patch_of(x)
    z_lo, z_hi = max(0.0, x[0] - 0.5 * x[1]), min(length, x[0] + 0.5 * x[1])
    at_fit, at_finer = (modes[modes["mesh"] == m].reset_index(drop=True) for m in (level, finer))
    rms_fit, rms_finer = at_fit["rms_pct"].iloc[0], at_finer["rms_pct"].iloc[0]
    mesh_error = 100.0 * np.max(np.abs(at_finer["our_hz"] / at_fit["our_hz"] - 1.0))
    base = fit.base
    work = "; ".join(f"{label}: {n} full solves, {seconds:.1f} s"
                     for label, (n, seconds) in fit.full_solves.items())
    lo, hi = bounds(body)
    out = [TITLE,
           "Figure 12's model is undocumented; the thesis's text names its mode types (modes 1 and 2 bending about "
           "x and y, mode 3 twisting about z, modes 4–5 combinations). We fit an **elastic side patch** on the "
           "transmitter's hex20 solid: the outer wall between z_lo and z_hi over an angular width w (centred on "
           "azimuth 0) on translational springs of stiffness k (N/m³) to A; a clamp is k → ∞. Parameters "
           f"(z_c, ℓ, w, log10 k) within [{', '.join(f'{a:g}' for a in lo)}] … [{', '.join(f'{b:g}' for b in hi)}]; "
           "objective: the first five frequency residuals f/f_Fig12 − 1 in order, plus "
           f"{TYPE_WEIGHT:g} × (1 − share of the named type in the effective mass) for modes 1–3; bounded "
           f"least squares (scipy `least_squares`, trf) from {len(fit.starts)} starts on the coarse mesh, "
           + (f"the best polished on the `{level}` mesh" if level != "coarse" else "the fit mesh")
           + f", the optimum re-solved on the `{finer}` mesh ("
           + ("one level finer" if finer != "default" or level == "coarse" else
              "one level coarser: a re-solve on the next finer mesh, 90 240 DOF, takes minutes on the SuperLU path; "
              "fine → 64×4×24 moves the base clamp's modes < 0.07 %, default → fine < 0.19 %, so the mesh error "
              "below is overstated")
           + "). K and M are assembled once per mesh, only the springs "
           f"change ({work}; {fit.seconds:.0f} s in all).\n" + _reduced_model(fit, level),
           f"**Fitted (mesh `{level}`):** wall z = {z_lo:.3f}–{z_hi:.3f} m (z_c = {x[0]:.3f} m, ℓ = {x[1]:.3f} m, "
           f"clipped to the tube), w = {x[2]:.1f}°, k = {patch.stiffness:.3g} N/m³ (the wall's own E/t is "
           f"{wall:.3g} N/m³, {wall / patch.stiffness:.0f}× stiffer). Frequencies {_hz(at_fit['our_hz'])} Hz against "
           f"Figure 12's {_hz(at_fit['figure12_hz'])} Hz: RMS **{rms_fit:.2f} %** on `{level}`, {rms_finer:.2f} % "
           f"on `{finer}`; the mesh error at the optimum (largest change of the five, `{level}` → `{finer}`) is "
           f"{mesh_error:.3f} %. Mode types on `{level}`: {', '.join(at_fit['our_type'])}. The base clamp on "
           f"`{level}`: {_hz(base['our_hz'])} Hz, RMS {base['rms_pct'].iloc[0]:.1f} %.\n"]
    table = at_fit[["mode", "figure12_hz", "figure12_type", "our_hz", "our_type", "type_share", "residual_pct"]].rename(
        columns={"our_hz": f"ours_{level}_hz", "our_type": f"type_{level}", "type_share": f"type_share_{level}",
                 "residual_pct": f"residual_{level}_pct"})
    table[f"ours_{finer}_hz"] = at_finer["our_hz"]
    table[f"residual_{finer}_pct"] = at_finer["residual_pct"]
    out.append(md_table(table, ".4g") + "\n")
    out.append(f"Sensitivity on `{level}` (`attachment_fit_sensitivity.csv`): each parameter alone, moved until the "
               "frequency RMS rises by one percentage point (Gauss–Newton step, then evaluated):\n")
    s = sens[["parameter", "value", "down_to", "up_to", "rms_at_down_pct", "rms_at_up_pct",
              "down_at_bound", "up_at_bound"]]
    out.append(md_table(s, ".4g") + "\n")
    starts = fit.starts
    out.append("Starts on the coarse mesh (`attachment_fit_starts.csv`): "
               + "; ".join(f"({r.start_z_centre_m:g} m, {r.start_z_length_m:g} m, {r.start_angular_width_deg:g}°, "
                           f"{r.start_log10_stiffness:g}) → ({r.z_centre_m:.2f} m, {r.z_length_m:.2f} m, "
                           f"{r.angular_width_deg:.0f}°, {r.log10_stiffness:.2f}), RMS {r.rms_pct:.2f} %"
                           for r in starts.itertuples()) + ".\n")
    pred = fit.prediction
    later = pred[pred["mode"] > len(at_fit)]
    out.append(f"Modes 6–{int(pred['mode'].max())} at the optimum (`{level}`, not fitted): {_hz(later['our_hz'])} Hz "
               f"against Figure 12's {_hz(later['figure12_hz'])} Hz (RMS "
               f"{np.sqrt(np.mean(np.square(later['residual_pct']))):.1f} %).\n")
    r_fit, r_finer = (rigid[rigid["mesh"] == m] for m in (level, finer))
    e = extent.set_index("mesh")
    out.append(f"**The same rectangle clamped** (RBE2, each mesh built with rings and meridians on the patch's "
               f"edges, `attachment_rigid_patch.csv`): {_hz(r_fit['our_hz'])} Hz on `{level}` (RMS "
               f"{r_fit['rms_pct'].iloc[0]:.0f} %), {_hz(r_finer['our_hz'])} Hz on `{finer}`. The selected nodes as "
               "computed: " + "; ".join(
                   f"`{m}` {int(e.loc[m, 'n_nodes'])} nodes, z {e.loc[m, 'z_min_m']:.3f}–{e.loc[m, 'z_max_m']:.3f} m, "
                   f"angle {e.loc[m, 'angle_min_deg']:.2f}° to {e.loc[m, 'angle_max_deg']:.2f}° (largest element "
                   f"edge {e.loc[m, 'max_axial_edge_m']:.3f} m, {e.loc[m, 'max_angular_edge_deg']:.2f}°)"
                   for m in (level, finer)) + " — the same physical region on both meshes.\n")
    out.append(
        "**What the fit can tell.** Figure 12's first five frequencies and the text's mode types are reproduced "
        f"to {rms_fit:.1f} % RMS by a *compliant* attachment over part of the wall: a clamp of the same region puts "
        f"mode 1 at {r_fit['our_hz'].iloc[0] / at_fit['figure12_hz'].iloc[0]:.1f}× Figure 12's frequency, and the base clamp "
        "cannot split the bending pair at all. So NASTRAN's tube was most likely held on one side through something "
        "much softer than its own wall (an interface, bracket or soft element), not clamped at its base. "
        "**What it cannot tell.** It is a fit of four parameters to five frequencies and three type shares, not a "
        "reconstruction: the tube is symmetric in z, so a patch and its mirror z → L − z give the same frequencies "
        "(the base end and the top end cannot be told apart); once the patch reaches an end of the tube, z_c and ℓ "
        "trade off (only the inner edge matters); the sensitivity shows how narrowly each parameter is fixed by "
        "the others held, not a confidence region; and any other compliant support with the same first five modes "
        "(a gimbal bracket, a different material or mesh in NASTRAN, none documented) would fit as well. Modes "
        f"6–{int(pred['mode'].max())}, not fitted, come out {np.mean(later['residual_pct']):+.0f} % on average against "
        "Figure 12's: the fitted patch reproduces the first five modes, not NASTRAN's model. The numbers above "
        "describe our model on the named meshes, not the thesis's.\n")
    return "\n".join(out)
