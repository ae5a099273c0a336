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
controller, on every model: the per-axis critical gain of the sampled-data linear closed loop
at α = 0 (brm_dyn.control.linear.sampled_critical_gains: each axis in turn, the others at its
reference gain; the gains where a closed-loop eigenvalue crosses the unit circle, from one
generalized eigenproblem per axis, equal to critical_gains' bisection to its tolerance — a
test compares them), the gain margin k_crit / k, and at each angle the control bandwidth
(brm_dyn.control.linear.rigid_body_crossover: the largest over the axes of the PD's gain
crossover on the rigid spacecraft, Hz) and whether the lowest free-free root lies below it
(1.0 / 0.0; NaN where that root is not converged), and whether it does at some angle (NaN
where no angle says so and some angle is undecided).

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
from brm_dyn.control.linear import AXES, rigid_body_crossover, sampled_critical_gains
from brm_dyn.plant import fe_plant
from brm_dyn.sweeps.sweep import run_tasks
from brm.studies.truth import convergence_estimate
from fem.attachment import BaseRegion, ElasticPatch, SidePatch
from fem.body import HollowCylinder, preset
from fem.modal_export import as_modal_set
from fem.model import build_model
from fem.scaling import cantilever_modes_shared, scaled_modal_quantities

CHUNK = 25  # scaled samples per task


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
        contract += [kcrit_column(cfg, m, a) for m in cfg.models for a in AXES]
        extra += [margin_column(cfg, m, a) for m in cfg.models for a in AXES]
        extra += [f"{q}_{m}_a{_deg(a)}{unit}" for m in cfg.models for q, unit in (("bandwidth", "_hz"),
                                                                                  ("below_bandwidth", ""))
                  for a in cfg.alpha_deg]
        extra += [f"below_bandwidth_{m}_any" for m in cfg.models]
    return {"contract": contract, "extra": extra}


def kcrit_column(cfg: UQConfig, model: str, axis: str) -> str:
    """The critical gain's column: ``kcrit_t<i>_N_m`` (the file contract) when the study has one
    model, ``kcrit_<model>_t<i>_N_m`` when it has several."""
    return f"kcrit_{axis}_N_m" if len(cfg.models) == 1 else f"kcrit_{model}_{axis}_N_m"


def margin_column(cfg: UQConfig, model: str, axis: str) -> str:
    """The gain margin k_crit / k's column, named like :func:`kcrit_column` (``gain_margin_t<i>``
    or ``gain_margin_<model>_t<i>``)."""
    return f"gain_margin_{axis}" if len(cfg.models) == 1 else f"gain_margin_{model}_{axis}"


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


def sample_spacecraft(cfg: UQConfig, sets: dict, values: dict, model: str) -> tuple:
    """({body: ModalSet at the sample's E and ρ}, its layout, {body: those sets × frequency_scale})
    of ``model``: ``sets`` from :func:`solve_sets`, ``values`` from :func:`sample_values`; the
    layout places both CMs on t1 ``spacing`` apart from the scaled sets' masses."""
    s = {b: scaled_set(sets[model][b], values[f"E_{b}"], values[f"rho_{b}"]) for b in BODIES}
    rigid = {b: rigid_body_from_mass_matrix(s[b].M_AR, f"{b}.M_AR") for b in BODIES}
    layout = side_by_side_layout({b: rigid[b].mass_kg for b in BODIES}, {b: rigid[b].cm_offset_m for b in BODIES},
                                 values["spacing"])
    return s, layout, {b: s[b].with_frequency_scale(cfg.frequency_scale) for b in BODIES}


def sample_plant(cfg: UQConfig, sets: dict, values: dict, model: str):
    """The linear model's plant (brm_dyn.plant.fe_plant, ``control_modes`` per body) of one sample."""
    _, layout, scaled = sample_spacecraft(cfg, sets, values, model)
    return fe_plant(scaled, layout, cfg.controller["control_modes"])


def evaluate(cfg: UQConfig, sets: dict, values: dict) -> dict:
    """The outputs (:func:`output_columns`) of one sample: ``sets`` from :func:`solve_sets` (for
    the sample, or the nominal solve when only scaled inputs vary), ``values`` from
    :func:`sample_values`."""
    out = {}
    alpha = np.radians(cfg.alpha_deg)
    n = cfg.n_modes
    for m in cfg.models:
        s, layout, scaled = sample_spacecraft(cfg, sets, values, m)
        for b in BODIES:
            for k in range(n):
                out[f"{b}_{m}_f{k + 1}_hz"] = float(s[b].frequencies_hz[k])
                out[f"{b}_{m}_f{k + 1}_type"] = s[b].mode_types[k]
        hz, err, out[f"{m}_bound_ratio"] = _free_free(scaled, layout, alpha, n, cfg.n_roots)
        for i, a in enumerate(cfg.alpha_deg):
            for k in range(cfg.n_roots):
                out[f"freefree_{m}_a{_deg(a)}_r{k + 1}_hz"] = hz[i, k]
                out[f"freefree_{m}_a{_deg(a)}_r{k + 1}_err_pct"] = err[i, k]
        if cfg.controller is not None:
            controller = Controller(values["gain"], values["tau"], (), Feedforward.NONE,
                                    cfg.controller["sample_period"])
            plant = fe_plant(scaled, layout, cfg.controller["control_modes"])
            for axis, k in zip(AXES, sampled_critical_gains(plant, controller, 0.0)):
                out[kcrit_column(cfg, m, axis)] = float(k)
                out[margin_column(cfg, m, axis)] = float(k) / values["gain"]
            for i, a in enumerate(cfg.alpha_deg):
                f_bw = float(rigid_body_crossover(plant, controller, alpha[i]).max()) / (2 * np.pi)
                out[f"bandwidth_{m}_a{_deg(a)}_hz"] = f_bw
                out[f"below_bandwidth_{m}_a{_deg(a)}"] = float(hz[i, 0] < f_bw) if np.isfinite(hz[i, 0]) else np.nan
            below = np.array([out[f"below_bandwidth_{m}_a{_deg(a)}"] for a in cfg.alpha_deg])
            out[f"below_bandwidth_{m}_any"] = 1.0 if np.any(below == 1.0) else (0.0 if np.all(below == 0.0) else np.nan)
    return out


@dataclass(frozen=True)
class Task:
    """Samples ((index, values), …) of one task and the sets they share (None: each sample is
    solved, :func:`solve_sets`)."""

    cfg: UQConfig
    samples: tuple
    sets: dict | None = None


def run_task(task: Task) -> list:
    """The rows of the task's samples: ``sample``, ``status`` (ok / failed), ``reason`` and the
    outputs; never raises for a sample's own failure."""
    rows = []
    with threadpool_limits(1):  # one BLAS thread per task: the parallelism is across tasks
        for i, values in task.samples:
            try:
                sets = task.sets if task.sets is not None else solve_sets(task.cfg, values)
                rows.append({"sample": i, "status": "ok", "reason": "",
                             **evaluate(task.cfg, sets, values)})
            except Exception as e:  # noqa: BLE001 — recorded with its reason, the study goes on
                rows.append({"sample": i, "status": "failed", "reason": f"{type(e).__name__}: {e}"})
    return rows


def tasks(cfg: UQConfig, table: pd.DataFrame) -> list:
    """The tasks of the design ``table`` (brm.uq.sampling.design): one FE sample each when the
    study needs FE solves, else chunks of CHUNK sharing the nominal solve (computed here)."""
    samples = [(int(r["sample"]), sample_values(cfg, r)) for r in table.to_dict("records")]
    if cfg.needs_fe:
        return [Task(cfg, (s,)) for s in samples]
    nominal = solve_sets(cfg, sample_values(cfg))
    return [Task(cfg, tuple(samples[i:i + CHUNK]), nominal) for i in range(0, len(samples), CHUNK)]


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
