"""The model of an uncertainty study: one sample's inputs → cantilever frequencies, coupling
bound, free-free roots at the chosen α with their stated errors, per-axis critical gains.

Exact shortcuts (no FE solve): E and ρ enter through :func:`fem.scaling.scaled_modal_quantities`
(ω² × e/s, M_AE × √s, M_AR × s on the same mesh; fem.scaling states why this is exact), the
spacing and the masses through the layout rule (both CMs on t1 ``spacing`` apart, B* at the
origin: brm_dyn.spacecraft.layout.side_by_side_layout from each scaled M_AR), the gain and τ through the
linear model. A sample of the geometry (R_i, R_o, L: both tubes), ν or the elastic patch's
stiffness is solved: both bodies meshed at the study's level with that geometry, one
cantilever solve per model (the receiver scaled from the transmitter by density,
fem.scaling.cantilever_modes_shared), then the same scaling for its E and ρ.

Per model and sample: the first ``n_modes`` cantilever frequencies (Hz, FE values) and mode
types of each body; the spacecraft coupling bound ratio of the n modes (largest over the
study's angles, brm_dyn.freefree.coupling.bound_ratio: < 1 physical); the free-free roots at each angle, from the
n-mode synthesis, with the stated error of brm.studies.truth.convergence_estimate (n vs 2n
modes; NaN where the root is outside the converged leading band), × ``frequency_scale``. With a
controller: the per-axis critical gain of the sampled-data linear closed loop at α = 0 on the
first model (brm_dyn.control.linear.critical_gains: each axis in turn, the others at its reference
gain), and the gain margin k_crit / k. The nominal plant's k₀ is scanned in ``KCRIT_SCAN`` log
steps over [1e3, 1e11] N·m and bisected to ``KCRIT_RTOL``; a sample's is bisected to the same
tolerance inside [k₀ / KCRIT_BRACKET, KCRIT_BRACKET k₀] when its loop is stable at the lower end
and unstable at the upper one, else scanned like k₀ (without a compensator the stable gains
of these loops are one interval from 0, so both searches find the same crossing; a test
compares them).

Samples run as tasks on any ``concurrent.futures`` executor (brm_dyn.sweeps.sweep.run_tasks): chunks
of ``CHUNK`` scaled samples sharing one nominal solve, or one FE sample per task. A sample that
fails (a mesh the geometry cannot have, an indefinite Eq 24 mass, a solver failure) is recorded
``failed`` with the reason; a task whose worker dies is rerun in a process of its own.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd
from threadpoolctl import threadpool_limits

from brm.uq.config import INPUTS, UQConfig
from brm.uq.sampling import design
from brm_dyn.control.laws import Controller, Feedforward
from brm_dyn.freefree.coupling import bound_ratio
from brm_dyn.freefree.fe_case import N_RIGID, fe_system
from brm_dyn.freefree.eigen import free_free_eigen
from brm_dyn.spacecraft.inertia import rigid_body_from_mass_matrix
from brm_dyn.spacecraft.layout import BODIES, side_by_side_layout
from brm_dyn.control.linear import AXES, critical_gains
from brm_dyn.plant import fe_plant
from brm_dyn.sweeps.sweep import run_tasks
from brm.studies.truth import convergence_estimate
from fem.attachment import BaseRegion, ElasticPatch, SidePatch
from fem.body import HollowCylinder, preset
from fem.modal_export import as_modal_set
from fem.model import build_model
from fem.scaling import cantilever_modes_shared, scaled_modal_quantities

CHUNK = 25  # scaled samples per task
KCRIT_SCAN, KCRIT_RTOL = 17, 1e-5  # half-decade scan of [1e3, 1e11] N·m, then bisection
KCRIT_BRACKET = 1.5  # a sample's search: [k₀ / 1.5, 1.5 k₀] about the nominal plant's k₀


def sample_values(cfg: UQConfig, row: dict | None = None) -> dict:
    """{NAME: value (SI)} of every input of INPUTS for one design row: sampled where uncertain,
    nominal otherwise (every value nominal without a row); E (both bodies) sets E_transmitter
    and E_receiver."""
    values = {n: float(row[n]) if row is not None and n in cfg.inputs else cfg.nominal(n) for n in INPUTS}
    if row is not None and "E" in cfg.inputs:
        values.update({f"E_{b}": values["E"] for b in BODIES})
    return values


def _region(cfg: UQConfig, values: dict):
    a = cfg.attachment
    if a["kind"] == "base":
        return BaseRegion()
    patch = SidePatch(**{k: a[k] for k in ("z_centre", "z_length", "angular_width_deg", "azimuth_deg")})
    return ElasticPatch(patch, values["attachment_stiffness"])


def solve_sets(cfg: UQConfig, values: dict) -> dict:
    """{model: {body: ModalSet without node shapes}}: 2 n_modes cantilever modes of both bodies
    with the sample's geometry and ν (and E under an elastic attachment), Figure 11 E and ρ
    otherwise (the scaling carries the sample's)."""
    elastic = cfg.attachment["kind"] == "elastic"
    bodies = {b: HollowCylinder(**{**preset(b).as_dict(), "inner_diameter": 2 * values["inner_radius"],
                                   "outer_diameter": 2 * values["outer_radius"], "length": values["length"],
                                   "poisson_ratio": values["nu"],
                                   **({"youngs_modulus": values[f"E_{b}"]} if elastic else {})})
              for b in BODIES}
    region = _region(cfg, values)
    out = {}
    for m in cfg.models:
        res = cantilever_modes_shared({b: build_model(bodies[b], m, cfg.mesh) for b in BODIES}, region,
                                      2 * cfg.n_modes)
        out[m] = {b: dataclasses.replace(as_modal_set(res[b], checks={}), shapes=None) for b in BODIES}
    return out


def scaled_set(s, youngs_modulus: float, density: float):
    """The ModalSet ``s`` carried to E = ``youngs_modulus`` and ρ = ``density`` on the same mesh
    (fem.scaling.scaled_modal_quantities)."""
    e, r = youngs_modulus / s.material["youngs_modulus"], density / s.material["density"]
    if e == 1.0 and r == 1.0:
        return s
    omega2, m_ae, m_ar = scaled_modal_quantities(s.generalized_stiffness, s.M_AE, s.M_AR, e, r)
    return dataclasses.replace(s, frequencies_hz=np.sqrt(omega2) / (2 * np.pi), generalized_stiffness=omega2,
                               M_AE=m_ae, M_AR=m_ar,
                               material={**s.material, "youngs_modulus": youngs_modulus, "density": density})


def _deg(a: float) -> str:
    return f"{a:g}"


def output_columns(cfg: UQConfig) -> dict:
    """{"contract": [...], "extra": [...]}: the output columns of uq_samples.csv in order; the
    contract's (``<body>_<model>_f<k>_hz``, ``freefree_<model>_a<deg>_r<k>_hz``,
    ``kcrit_t<i>_N_m``), then the extras (mode types, bound ratios, stated errors, gain margins)."""
    contract = [f"{b}_{m}_f{k}_hz" for m in cfg.models for b in BODIES for k in range(1, cfg.n_modes + 1)]
    contract += [f"freefree_{m}_a{_deg(a)}_r{k}_hz" for m in cfg.models for a in cfg.alpha_deg
                 for k in range(1, cfg.n_roots + 1)]
    extra = [f"{b}_{m}_f{k}_type" for m in cfg.models for b in BODIES for k in range(1, cfg.n_modes + 1)]
    extra += [f"{m}_bound_ratio" for m in cfg.models]
    extra += [f"freefree_{m}_a{_deg(a)}_r{k}_err_pct" for m in cfg.models for a in cfg.alpha_deg
              for k in range(1, cfg.n_roots + 1)]
    if cfg.controller is not None:
        contract += [f"kcrit_{a}_N_m" for a in AXES]
        extra += [f"gain_margin_{a}" for a in AXES]
    return {"contract": contract, "extra": extra}


def _free_free(sets: dict, layout, alpha_rad: np.ndarray, n: int, n_roots: int) -> tuple:
    """(hz, stated error %) (n_α, n_roots) of the n-mode synthesis, NaN outside the converged
    band, and the spacecraft bound ratio of its n modes at each angle (brm_dyn.freefree.coupling)."""
    hz = {}
    for k in (2 * n, n):
        system, M, K, _ = fe_system(sets, layout, alpha_rad, n_modes=k)
        r = free_free_eigen(M, K, N_RIGID, system.alpha_rad, modes=False)
        if r.unstable.any():
            raise ValueError(f"Eq 24's mass is indefinite with {k} modes per body ({int(r.unstable.sum())} imaginary "
                             "roots): the coupling exceeds the physical bound")
        hz[k] = r.frequencies_hz.real
    _, stated, converged = convergence_estimate(hz[n], hz[2 * n])
    keep = converged[:, :n_roots]
    bound = [bound_ratio(np.vstack([getattr(system, b).M_AEO[i, :, 3:] for b in BODIES]), system.M_ARO[i, 3:, 3:])
             for i in range(alpha_rad.size)]
    return np.where(keep, hz[n][:, :n_roots], np.nan), np.where(keep, stated[:, :n_roots], np.nan), max(bound)


def sample_critical_gains(plant, controller, k_nominal=None) -> np.ndarray:
    """(3,) per-axis critical gains (N·m) of ``plant`` under ``controller`` at α = 0: the full
    scan without ``k_nominal``, else the bracket about it (module docstring)."""
    if k_nominal is None:
        return critical_gains(plant, controller, 0.0, n_scan=KCRIT_SCAN, rtol=KCRIT_RTOL)
    out = np.full(3, np.nan)
    for axis, k0 in enumerate(k_nominal):
        if np.isfinite(k0):
            out[axis] = critical_gains(plant, controller, 0.0, k_low=k0 / KCRIT_BRACKET, k_high=k0 * KCRIT_BRACKET,
                                       n_scan=2, rtol=KCRIT_RTOL, axes=(axis,))[axis]
        if not np.isfinite(out[axis]):  # the crossing is outside the bracket, or there is none
            out[axis] = critical_gains(plant, controller, 0.0, n_scan=KCRIT_SCAN, rtol=KCRIT_RTOL,
                                       axes=(axis,))[axis]
    return out


def evaluate(cfg: UQConfig, sets: dict, values: dict, k_nominal=None) -> dict:
    """The outputs (:func:`output_columns`) of one sample: ``sets`` from :func:`solve_sets` (for
    the sample, or the nominal solve when only scaled inputs vary), ``values`` from
    :func:`sample_values`, ``k_nominal`` the nominal critical gains (:func:`sample_critical_gains`)."""
    out = {}
    alpha = np.radians(cfg.alpha_deg)
    n = cfg.n_modes
    for j, m in enumerate(cfg.models):
        s = {b: scaled_set(sets[m][b], values[f"E_{b}"], values[f"rho_{b}"]) for b in BODIES}
        for b in BODIES:
            for k in range(n):
                out[f"{b}_{m}_f{k + 1}_hz"] = float(s[b].frequencies_hz[k])
                out[f"{b}_{m}_f{k + 1}_type"] = s[b].mode_types[k]
        rigid = {b: rigid_body_from_mass_matrix(s[b].M_AR, f"{b}.M_AR") for b in BODIES}
        layout = side_by_side_layout({b: rigid[b].mass_kg for b in BODIES}, {b: rigid[b].cm_offset_m for b in BODIES},
                                     values["spacing"])
        scaled = {b: s[b].with_frequency_scale(cfg.frequency_scale) for b in BODIES}
        hz, err, out[f"{m}_bound_ratio"] = _free_free(scaled, layout, alpha, n, cfg.n_roots)
        for i, a in enumerate(cfg.alpha_deg):
            for k in range(cfg.n_roots):
                out[f"freefree_{m}_a{_deg(a)}_r{k + 1}_hz"] = hz[i, k]
                out[f"freefree_{m}_a{_deg(a)}_r{k + 1}_err_pct"] = err[i, k]
        if j == 0 and cfg.controller is not None:
            c = cfg.controller
            controller = Controller(values["gain"], values["tau"], (), Feedforward.NONE, c["sample_period"])
            k_crit = sample_critical_gains(fe_plant(scaled, layout, c["control_modes"]), controller, k_nominal)
            for axis, k in zip(AXES, k_crit):
                out[f"kcrit_{axis}_N_m"] = float(k)
                out[f"gain_margin_{axis}"] = float(k) / values["gain"]
    return out


@dataclass(frozen=True)
class Task:
    """Samples ((index, values), …) of one task, the sets they share (None: each sample is
    solved, :func:`solve_sets`) and the nominal critical gains (None: no controller)."""

    cfg: UQConfig
    samples: tuple
    sets: dict | None = None
    k_nominal: tuple | None = None


def run_task(task: Task) -> list:
    """The rows of the task's samples: ``sample``, ``status`` (ok / failed), ``reason`` and the
    outputs; never raises for a sample's own failure."""
    rows = []
    with threadpool_limits(1):  # one BLAS thread per task: the parallelism is across tasks
        for i, values in task.samples:
            try:
                sets = task.sets if task.sets is not None else solve_sets(task.cfg, values)
                rows.append({"sample": i, "status": "ok", "reason": "",
                             **evaluate(task.cfg, sets, values, task.k_nominal)})
            except Exception as e:  # noqa: BLE001 — recorded with its reason, the study goes on
                rows.append({"sample": i, "status": "failed", "reason": f"{type(e).__name__}: {e}"})
    return rows


def tasks(cfg: UQConfig, table: pd.DataFrame) -> list:
    """The tasks of the design ``table`` (brm.uq.sampling.design): one FE sample each when the
    study needs FE solves, else chunks of CHUNK sharing the nominal solve; the nominal solve
    (where a task shares it or a controller needs k₀) and its critical gains are computed here."""
    samples = [(int(r["sample"]), sample_values(cfg, r)) for r in table.to_dict("records")]
    nominal = solve_sets(cfg, sample_values(cfg)) if not cfg.needs_fe or cfg.controller is not None else None
    k0 = None
    if cfg.controller is not None:
        k0 = tuple(evaluate(cfg, nominal, sample_values(cfg))[f"kcrit_{a}_N_m"] for a in AXES)
    if cfg.needs_fe:
        return [Task(cfg, (s,), None, k0) for s in samples]
    return [Task(cfg, tuple(samples[i:i + CHUNK]), nominal, k0) for i in range(0, len(samples), CHUNK)]


def run_study(cfg: UQConfig, executor=None, *, progress: bool = True) -> pd.DataFrame:
    """The sample table of ``cfg`` (uq_samples.csv, brm.uq.output): the design, then each
    evaluation's status, reason and outputs, in sample order, the same on every executor."""
    table = design(cfg.inputs, cfg.samples, cfg.method, cfg.seed)
    work = tasks(cfg, table)
    rows = {}
    for task, result in zip(work, run_tasks(run_task, work, executor, progress=progress, desc="uq samples",
                                            unit="task")):
        if isinstance(result, dict):  # the task itself failed (executor error, worker died twice)
            result = [{"sample": i, **result} for i, _ in task.samples]
        rows.update({r["sample"]: r for r in result})
    cols = output_columns(cfg)
    results = pd.DataFrame([rows[i] for i in table["sample"]])
    results = results.reindex(columns=["sample", "status", "reason", *cols["contract"], *cols["extra"]])
    out = table.merge(results, on="sample", how="left", validate="one_to_one")
    out["seed"] = cfg.seed
    return out
