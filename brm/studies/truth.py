"""The free-free truth: the assembled spacecraft solved as one FE model (:mod:`fem.assembled`)
against the component-mode synthesis (CMS, Eq 12–18, 24–25) on the same meshes, and the
convergence of the CMS in retained cantilever modes.

Placements from the layout at gimbal angle α (Eq 14, 18): the transmitter's body frame is
parallel to {B}, x = ξ + origin_τ; the receiver is turned by +α about t1 through B*,
x_B = ᵗC^ρ(α)(origin_ρ + ξ) with ᵗC^ρ = R_x(+α). Both attachment regions join one free
reference node at B* (the {B} origin), whose six DOF are the CMS rigid coordinates U.

The CMS with n cantilever modes per body is exactly Rayleigh–Ritz on the basis
Ψ = [Φ_E,τ, Φ_E,ρ, G] of the assembled model (each body's cantilever modes embedded and turned,
then the six rigid motions G about B*, which are Eq 12's Φ_R U_A with U_A = T U of Eq 15–18 for
a rigid interface): Ψᵀ M Ψ is Eq 24's M and Ψᵀ K Ψ = diag(ω², 0), checked at every sampled
angle. Hence (Rayleigh–Ritz, Cauchy interlacing) the k-th CMS root is ≥ the k-th full root and
does not rise when modes are added, and a CMS mode x maps to the physical DOF as Ψ x. The
full model's mode φ is compared with Ψ x by the mass-weighted MAC; the full model's degenerate
pairs (uncoupled ovalling pairs) by the sum over the pair (the squared cosine of the angle to
the pair's plane), and CMS and full roots are paired by the assignment that maximizes it.

Errors (per root k in sort order, percent): where the full model is solved, the truth
e_k = f_k,CMS / f_k,full − 1 ≥ 0; at every angle of the sweep the estimate d_k = f_k(n) /
f_k(2n) − 1, a lower bound of e_k (the 2n-mode CMS lies between); at the sampled angles of the
solid the ratio e_k / d_k was 1.4–1.9 (default mesh, n = 20), so the stated error is
``ERROR_FACTOR`` × d_k (at least ``ROUND_OFF_PCT``, and at least e_k where it is known), and a
self-check verifies that it bounds e_k at every sampled angle for every root it calls
converged: those of the leading band whose stated errors are all ≤ ``TOLERANCE_PCT``
(:func:`_leading_band`; at the solid's α = 0 the 22nd root, 82.6 Hz, is 0.21 % off with n = 20
while f(20) = f(40) in that order: the 40-mode synthesis still places a coupled mode above an
exact ovalling pair, so a root above the band may look converged and not be).
The estimates are scale-free: they hold unchanged for the ω-scaled sweep (S ≠ 1).

The full model at each sampled angle is solved by :func:`fem.assembled.free_free_ritz_modes`:
Rayleigh–Ritz on the 2n-mode synthesis basis widened by each body's block Krylov vectors of its
interior's inertia load (built once per body for all angles), which converges to the full model
well below the bodies' highest cantilever mode kept; each root is certified by its residual to within
``fem.assembled.RITZ_RTOL`` (relative, on λ) of a root of the full model, checked at every angle
(``full_model_root_bound_max_rel@α``), and their number by Sylvester's law of inertia; an angle
where either fails is solved by Lanczos. The Rayleigh–Ritz check allows for that bound.
"""

import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.optimize import linear_sum_assignment
from threadpoolctl import threadpool_limits

from brm_dyn.freefree.expansion import body_placement
from brm_dyn.freefree.fe_case import N_RIGID, fe_free_free, fe_system
from brm_dyn.freefree.eigen import free_free_eigen
from brm_dyn.spacecraft.layout import BODIES
from brm_dyn.freefree.tracking import labels_by_id, mode_labels, track_modes
from fem.assembled import InteriorFactors, Placement, assemble_bodies, free_free_ritz_modes
from fem.checks import check_record
from fem.modal_export import as_modal_set
from fem.modes import MAX_MODES
from fem.scaling import cantilever_modes_shared
from modal_data import degenerate_groups

TOLERANCE_PCT = 0.5  # a root is shown as converged where its stated error is at most this
ERROR_FACTOR = 3.0  # stated error = ERROR_FACTOR × (f(n) / f(2n) − 1), module docstring
BOUND_TOL_PCT = 1e-7  # Rayleigh–Ritz: CMS ≥ full to round-off (percent)
# The least error stated (percent): both eigen-solvers' round-off on a root (exact roots, e.g.
# the uncoupled ovalling pairs, agree between CMS and full model to ~1e-10 %).
ROUND_OFF_PCT = 1e-6
BASIS_RTOL = 1e-9  # Ψᵀ M Ψ against Eq 24's M, relative (Frobenius)
MAC_DECIMALS = 9  # the pairing's MAC is compared to this many decimals (ties: _truth_at)


def placements(layout, models: dict, alpha_rad: float, region=None) -> list:
    """[transmitter, receiver] fem Placements at gimbal angle ``alpha_rad`` (module docstring);
    ``models``: {body: FEModel}; ``region``: the attachment region of both (default base)."""
    extra = {} if region is None else {"region": region}
    return [Placement(models[b], *body_placement(layout, b, alpha_rad), **extra) for b in BODIES]


@dataclass(frozen=True)
class ModelTruth:
    """One model's free-free convergence. Sweep arrays are (n_α, 2n) in sort order (2n = the
    elastic roots of the n-mode CMS): ``hz`` (n modes, unscaled), ``estimate_pct``,
    ``stated_error_pct``, ``trusted`` (the leading band with stated ≤ TOLERANCE_PCT), ``ids`` (tracked mode ids);
    ``labels`` {id: "<body> <type>"}; ``truth`` the MAC-paired table at the sampled angles
    (empty when none); ``truth_sorted_pct`` {α deg: (2n,) e_k in sort order}; ``solve_s`` {α deg: full-model solve wall time, s,
    by Rayleigh–Ritz on the bodies' interior bases}; ``solve_methods`` {α deg: how it was solved (fem.assembled)};
    ``factor_s`` the wall time of the bodies' interior factorizations and bases (once for all angles, s); ``checks``;
    ``full_shapes`` {α deg: {body: (2n, n_nodes, n_comp)}}: the full model's mode paired with each CMS
    root (sort order), on every node of the body's mesh, body frame (:func:`_full_shapes`)."""

    model: str
    n_modes: int
    n_modes_reference: int
    alpha_rad: np.ndarray
    hz: np.ndarray
    estimate_pct: np.ndarray
    stated_error_pct: np.ndarray
    trusted: np.ndarray
    ids: np.ndarray
    labels: dict
    truth: pd.DataFrame
    truth_sorted_pct: dict
    solve_s: dict
    solve_methods: dict
    factor_s: float
    n_dof: int
    checks: dict
    full_shapes: dict = field(default_factory=dict)

    @property
    def converged_roots(self) -> np.ndarray:
        """Sort-order indices k (0-based) converged at every angle: the leading band 0 … K − 1."""
        return np.flatnonzero(self.trusted.all(axis=0))

    @property
    def trusted_up_to_hz(self) -> float:
        """Below this frequency (Hz, unscaled) every drawn root at every angle is converged: the
        lowest value over α of the first root (n-mode synthesis) outside the band there."""
        first_out = self.trusted.sum(axis=1)
        inside = first_out < self.hz.shape[1]
        return float(self.hz[inside, first_out[inside]].min()) if inside.any() else float("inf")


def convergence_estimate(hz_n: np.ndarray, hz_2n: np.ndarray) -> tuple:
    """The n vs 2n rule (module docstring) on roots in sort order: ``hz_n`` (n_α, k) of the
    n-mode synthesis, ``hz_2n`` (n_α, ≥ k) of the 2n-mode one (Hz, any common scale). Returns
    (estimate_pct = 100 (f(n) / f(2n) − 1), stated_error_pct = max(ERROR_FACTOR × estimate,
    ROUND_OFF_PCT), converged = the leading band with stated error ≤ TOLERANCE_PCT), each (n_α, k)."""
    estimate = 100 * (hz_n / hz_2n[:, :hz_n.shape[1]] - 1)
    stated = np.maximum(ERROR_FACTOR * estimate, ROUND_OFF_PCT)
    return estimate, stated, _leading_band(stated)


def _leading_band(stated: np.ndarray) -> np.ndarray:
    """(n_α, n) bool: root k is converged at angle i when it and every root below it there
    have stated error ≤ TOLERANCE_PCT (a mode the synthesis places too high shifts the order of
    all roots above its true value, so only a leading band is trustworthy)."""
    return np.cumprod(stated <= TOLERANCE_PCT, axis=1).astype(bool)


def _mac_pairs(full, x, m_psi, psi, groups):
    """Group MAC (n_full × n_cms) of the full modes against the CMS modes Ψ x, mass-weighted,
    and the products P = φᵀ M Ψ x (n_full × n_cms)."""
    p = full.elastic_modes.T @ m_psi @ x  # φᵀ M Ψ x; φ M-orthonormal
    norm = np.einsum("ij,ij->j", x, psi.T @ m_psi @ x)
    single = p**2 / norm
    grouped = np.empty_like(single)
    for g in groups:
        grouped[g] = single[g].sum(axis=0)
    return grouped, p


def _full_shapes(am, full, p, groups, pairs) -> dict:
    """{body: (n_cms, n_nodes, n_comp) float32}: for each CMS mode j paired with full root k, the
    full model's mode in the plane of k's degenerate group nearest Ψ x_j, Σ_{i∈g} P_ij φ_i
    scaled to unit modal mass (a single root: ±φ_k, the sign of Ψ x_j), as each body's nodal
    field in its body frame (m, rad per unit modal amplitude; ModeShapes' components)."""
    group_of = {int(k): g for g in groups for k in g}
    v = np.zeros((full.elastic_modes.shape[0], p.shape[1]))
    for k, j in pairs:
        g = group_of[int(k)]
        v[:, j] = full.elastic_modes[:, g] @ p[g, j] / np.linalg.norm(p[g, j])
    return {b: am.body_field(i, v).astype(np.float32) for i, b in enumerate(BODIES)}


def _truth_at(layout, models, res, sets, n, alpha_deg, region, q_grid, ids_grid, labels, interiors):
    """Rows of the truth table at one angle, the sorted-index truth errors, the solve time
    (s, without the bodies' interior factorizations and bases), how it was solved, and the
    checks; the full model is solved by Rayleigh–Ritz on the bodies' interior bases in
    ``interiors`` (fem.assembled.free_free_ritz_modes: its cantilever modes ``res`` and Krylov
    blocks, each root certified by its residual)."""
    a = np.radians(alpha_deg)
    am = assemble_bodies(placements(layout, models, a, region), interiors=interiors)
    t0, once = time.perf_counter(), interiors.factor_s + interiors.basis_s
    full = free_free_ritz_modes(am, 2 * n, interiors, [res[b] for b in BODIES])
    solve_s = time.perf_counter() - t0 - (interiors.factor_s + interiors.basis_s - once)
    system, m_eq24, k_eq24, _ = fe_system(sets, layout, [a], n_modes=n)
    cms = free_free_eigen(m_eq24, k_eq24, N_RIGID, system.alpha_rad)  # fe_free_free on the system built once
    psi = np.hstack([am.embed(i, res[b].phi_E[:, :n]) for i, b in enumerate(BODIES)] + [am.rigid_modes()])
    m_psi = am.M @ psi
    basis_err = np.linalg.norm(psi.T @ m_psi - m_eq24[0]) / np.linalg.norm(m_eq24[0])
    f_full, f_cms = full.elastic_frequencies_hz[:2 * n], cms.frequencies_hz[0].real
    x = cms.modes[0]
    with threadpool_limits(limits=1, user_api="blas"):  # small dense products: one thread is fastest
        groups = degenerate_groups(f_full)
        mac, p = _mac_pairs(full, x, m_psi, psi, groups)
        mac = mac[:f_full.size]
    # rounded: the members of a degenerate pair share one group MAC and modes without a counterpart all
    # have MAC ≈ 0; such ties are broken by root order, not by the solver's round-off
    rows_k, cols_j = linear_sum_assignment(-np.round(mac, MAC_DECIMALS))
    shapes = _full_shapes(am, full, p, groups, zip(rows_k, cols_j))
    # ids at this angle: one tracking step from the nearest sweep angle
    i = int(np.argmin(np.abs(q_grid[0] - a)))
    step = track_modes(np.stack([q_grid[1][i], x[:2 * n]]), np.stack([q_grid[2][i], f_cms]))[1]
    ids = ids_grid[i][step]
    rows = [{"alpha_deg": alpha_deg, "full_root": k + 1, "full_hz": f_full[k], "cms_root": j + 1,
             "cms_hz": f_cms[j], "diff_pct": 100 * (f_cms[j] / f_full[k] - 1), "mac": mac[k, j],
             "mode_id": int(ids[j]), "mode": labels.get(int(ids[j]), "")} for k, j in zip(rows_k, cols_j)]
    sorted_err = 100 * (f_cms[:f_full.size] / f_full - 1)
    full_checks = full.checks()
    # the full roots' certified distance from the model's (f, percent; 0 where Lanczos solved them)
    bound_pct = (0.0 if full.eigenvalue_bound is None else
                 50.0 * full.eigenvalue_bound[N_RIGID:N_RIGID + f_full.size] / full.eigenvalues[N_RIGID:N_RIGID + f_full.size])
    checks = {f"rigid_roots_max_abs_hz@{alpha_deg:g}": full_checks["rigid_roots_max_abs_hz"],
              f"synthesis_basis_vs_eq24_rel@{alpha_deg:g}": check_record(basis_err, BASIS_RTOL),
              # how far any CMS root lies below the full model's root of the same order, beyond that root's bound
              f"rayleigh_ritz_violation_max_pct@{alpha_deg:g}": check_record(max(0.0, -(sorted_err + bound_pct).min()),
                                                                             BOUND_TOL_PCT)}
    if "elastic_root_bound_max_rel" in full_checks:  # each root certified by its residual (not on the Lanczos path)
        checks[f"full_model_root_bound_max_rel@{alpha_deg:g}"] = full_checks["elastic_root_bound_max_rel"]
    return rows, sorted_err, solve_s, full.factor_method, am.n_dof, checks, shapes


def reference_modes(n_modes: int, models) -> int:
    """The cantilever modes per body of the study's reference synthesis: 2n, at most MAX_MODES
    and below every model's free DOF (``models``: FEModels)."""
    return min(2 * n_modes, MAX_MODES, *(m.n_dof - 7 for m in models))


def free_free_truth(models: dict, region, layout, n_modes: int, alpha_rad, truth_angles_deg=(),
                    model: str = "", solved: dict | None = None) -> ModelTruth:
    """The convergence study of one model (module docstring): cantilever modes with 2n per body
    (:func:`reference_modes`; one solve, the other body scaled where only the density differs:
    :mod:`fem.scaling`), the n- and 2n-mode CMS over ``alpha_rad``, tracking, and the full model
    at ``truth_angles_deg`` (each body's interior factored and its Ritz basis built once for all
    angles, each angle solved by Rayleigh–Ritz on them and certified: :func:`fem.assembled.free_free_ritz_modes`). ``models``: {body: FEModel}; ``region``:
    the attachment region; ``solved``: {body: CantileverModes} of those models on that region
    with at least 2n modes, already solved (e.g. the main job's), else they are solved here."""
    n2 = reference_modes(n_modes, models.values())
    if solved is None:
        res = cantilever_modes_shared(models, region, n2)
    else:
        res = {b: solved[b].leading(n2) for b in BODIES}
    sets = {b: as_modal_set(res[b], checks={}) for b in BODIES}
    alpha = np.asarray(alpha_rad, dtype=float)
    cms_n = fe_free_free(sets, layout, alpha, n_modes=n_modes)
    system, m24, k24, _ = fe_system(sets, layout, alpha, n_modes=n2)
    cms_2n = free_free_eigen(m24, k24, N_RIGID, system.alpha_rad, modes=False)
    hz = cms_n.frequencies_hz.real
    n_roots = hz.shape[1]
    estimate, stated, claimed = convergence_estimate(hz, cms_2n.frequencies_hz.real)
    q = cms_n.modes[:, :n_roots, :]
    ids = track_modes(q, hz)
    types = {b: sets[b].mode_types[:n_modes] for b in BODIES}
    labels = labels_by_id(ids, [mode_labels(q[i], n_modes, types) for i in range(alpha.size)])
    rows, truth_sorted, solve_s, methods, checks, n_dof, full_shapes = [], {}, {}, {}, {}, 0, {}
    interiors = InteriorFactors()
    for a_deg in truth_angles_deg:
        r, err, t, methods[float(a_deg)], n_dof, c, full_shapes[float(a_deg)] = _truth_at(
            layout, models, res, sets, n_modes, float(a_deg), region, (alpha, q, hz), ids, labels, interiors)
        rows += r
        solve_s[float(a_deg)] = t
        truth_sorted[float(a_deg)] = err[:n_roots]
        checks.update(c)
        # the estimate-based error must bound the truth wherever it calls a root converged
        # (at the nearest sweep angle, the sampled angle itself on the default grid)
        i = int(np.argmin(np.abs(alpha - np.radians(a_deg))))
        worst = float(np.max(err[:n_roots][claimed[i]] - stated[i][claimed[i]], initial=0.0))
        checks[f"truth_above_stated_error_max_pct@{a_deg:g}"] = check_record(worst, ROUND_OFF_PCT)
        on_grid = np.isclose(alpha, np.radians(a_deg), rtol=0, atol=1e-12)
        stated[on_grid] = np.maximum(stated[on_grid], err[:n_roots])
    checks["estimate_below_zero_max_pct"] = check_record(max(0.0, -estimate.min()), BOUND_TOL_PCT)
    return ModelTruth(model, n_modes, n2, alpha, hz, estimate, stated, _leading_band(stated), ids, labels,
                      pd.DataFrame(rows), truth_sorted, solve_s, methods, interiors.factor_s + interiors.basis_s, n_dof,
                      checks, full_shapes)


def tracked_table(t: ModelTruth, frequency_scale: float = 1.0) -> pd.DataFrame:
    """Long table of the sweep: one row per angle and root, with its mode id, label, frequency
    (Hz, × S), stated error (%) and whether it is converged."""
    n_a, n = t.hz.shape
    return pd.DataFrame({
        "alpha_deg": np.repeat(np.degrees(t.alpha_rad), n), "root": np.tile(np.arange(1, n + 1), n_a),
        "mode_id": t.ids.ravel(), "mode": [t.labels[int(k)] for k in t.ids.ravel()],
        "frequency_hz": t.hz.ravel() * frequency_scale, "stated_error_pct": t.stated_error_pct.ravel(),
        "converged": t.trusted.ravel()})


def converged_table(t: ModelTruth, frequency_scale: float = 1.0) -> pd.DataFrame:
    """The converged roots only: sort index, range over α (Hz, × S), the largest stated error
    over α, and the largest truth error at the sampled angles (NaN where none ran)."""
    rows = []
    truth_err = np.max(list(t.truth_sorted_pct.values()), axis=0) if t.truth_sorted_pct else None
    for k in t.converged_roots:
        ids = np.unique(t.ids[:, k])
        rows.append({"root": k + 1, "f_min_hz": t.hz[:, k].min() * frequency_scale,
                     "f_max_hz": t.hz[:, k].max() * frequency_scale,
                     "stated_error_pct": t.stated_error_pct[:, k].max(),
                     "truth_error_pct": np.nan if truth_err is None else truth_err[k],
                     "modes": "; ".join(sorted({t.labels[int(i)] for i in ids}))})
    return pd.DataFrame(rows)


def free_free_truth_section(inp, d) -> str:
    """Report section: per model the converged free-free roots with their stated errors, the
    trust frequency, the MAC-paired table against the full FE model and its solve time; writes
    ``freefree_tracked_<model>.csv`` and ``freefree_truth_<model>.csv``."""
    from brm.report.markdown import md_table, write_table_csv

    truth, scale = inp.truth or {}, inp.cfg.frequency_scale
    out = ["## Free-free roots: converged band, and the assembled spacecraft as one FE model\n"]
    if not truth:
        return "\n".join(out + [inp.skipped_note("truth") or "Not run.\n"])
    out.append(
        f"Every free-free root of Eq 25 is listed only where it is converged in retained cantilever modes: its "
        f"stated error, {ERROR_FACTOR:g} × (f(n) / f(2n) − 1) at every angle of the sweep (n modes per body against "
        "2n; and at least the true error where the full FE model ran), is at most "
        f"{TOLERANCE_PCT:g} %, and so is every lower root's (roots are compared in order, the order the "
        "Rayleigh–Ritz bound speaks of; a mode the synthesis puts too high shifts the order above it, so only "
        "a leading band can be trusted — exact roots higher up, such as uncoupled ovalling pairs, are not "
        "claimed). The full model is both bodies' meshes placed by the layout (receiver turned by +α about "
        "t1 through B*), their base faces joined rigidly to one free node at B*, solved free-free with no modal "
        "reduction: it is the exact answer the synthesis converges to on the same meshes (mesh error is section "
        "2's subject). Frequencies below are × S; errors are relative and do not depend on S. Curves in the plots "
        "follow each mode by MAC from angle to angle (mode id, labelled by its dominant body and cantilever mode "
        "type); unconverged roots are drawn grey dotted.\n")
    for m, t in truth.items():
        write_table_csv(tracked_table(t, scale), d / f"freefree_tracked_{m}.csv")
        conv = converged_table(t, scale)
        n_roots = t.hz.shape[1]
        out.append(f"**{m}**: n = {t.n_modes} modes per body (reference 2n = {t.n_modes_reference}); the first "
                   f"{len(conv)} of the {n_roots} elastic roots are converged at every angle, so the curves can "
                   f"be trusted up to {t.trusted_up_to_hz * scale:.2f} Hz (the lowest root outside the band at "
                   f"any angle). Tracked sweep, every root with its stated error: `freefree_tracked_{m}.csv`.\n")
        out.append(md_table(conv, ".4g") + "\n")
        if t.truth.empty:
            out.append(f"No full FE model ran for {m} (the stated errors are from the n vs 2n estimate only).\n")
            continue
        write_table_csv(t.truth, d / f"freefree_truth_{m}.csv")
        worst = max(float(e.max()) for e in t.truth_sorted_pct.values())
        bounds = [t.checks[k]["value"] for a in t.solve_s if (k := f"full_model_root_bound_max_rel@{a:g}") in t.checks]
        by_lanczos = [f"{a:g}°" for a in t.solve_s if f"full_model_root_bound_max_rel@{a:g}" not in t.checks]
        shown = t.truth[t.truth["cms_root"].isin(t.converged_roots + 1)]
        out.append(f"Full FE model ({t.n_dof} DOF) at α = {', '.join(f'{a:g}' for a in t.solve_s)}°: every CMS "
                   f"root lies at or above the full model's root of the same order (Rayleigh–Ritz; largest gap "
                   f"over all {n_roots} roots {worst:.3g} %). It is solved by Rayleigh–Ritz on a basis built once per "
                   f"body for all angles — the body's {t.n_modes_reference} cantilever modes and block Krylov vectors "
                   f"of its interior's inertia load under a rigid motion of B* — which holds the modes well below the "
                   f"bodies' highest cantilever mode kept; each root is certified by its residual to lie within "
                   + (f"{max(bounds):.2g} (relative, on λ, largest over roots and angles)" if bounds else "its bound")
                   + " of a root of the full model, and their number by Sylvester's law of inertia (an angle where "
                   f"either fails is solved by Lanczos instead: {', '.join(by_lanczos) or 'none'}; "
                   f"{'; '.join(sorted(set(t.solve_methods.values())))}). Its solve time per angle ({2 * t.n_modes} elastic + 6 rigid roots) and the "
                   f"bodies' factorizations and bases are in the wall-time section. MAC-paired roots (mass-weighted "
                   f"MAC; a degenerate pair counted as a plane), converged ones only; all in `freefree_truth_{m}.csv`:\n")
        show = shown.assign(full_hz=shown["full_hz"] * scale, cms_hz=shown["cms_hz"] * scale)
        out.append(md_table(show[["alpha_deg", "full_root", "full_hz", "cms_hz", "diff_pct", "mac", "mode_id",
                                  "mode"]], ".4g") + "\n")
    return "\n".join(out)


def solve_times(truth: dict) -> dict:
    """{label: s} of every full-model free-free solve and of each model's interior
    factorizations (once for all angles), for the run's wall-time table."""
    out = {}
    for m, t in truth.items():
        if t.solve_s:
            out[f"  full FE free-free, {m}, body interiors: factors and Ritz bases (once)"] = t.factor_s
        out.update({f"  full FE free-free, {m}, α = {a:g}°": s for a, s in t.solve_s.items()})
    return out
