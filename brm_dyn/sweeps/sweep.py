"""Gain and compensator sweeps (thesis Figures 18–20) over any ``concurrent.futures.Executor``.

A sweep is a list of frozen, picklable :class:`Case` s. :func:`run_case` is the one function
that touches the simulator (brm_dyn.simulation.engagement): it builds the case's plant (once per worker
process, from the :class:`ModalSetRef`), runs the nonlinear simulation and returns the figures
of merit with a status — ``stable``, ``unstable`` (with the reason) or ``failed`` (with the
reason: a bad input, the wall-clock limit, any exception). :func:`run_sweep` maps it over an
executor (default: a local process pool over every core; a Dask cluster through
``Client.get_executor()``, see :func:`dask_executor`) and returns one pandas table in case
order, so every executor gives the same table.

Figures of merit: brm_dyn.simulation.engagement.FiguresOfMerit at the end of the run (rate_error_rad_s
over the last RATE_WINDOW_S = the thesis's "Max Rate Error at 20 seconds", angle_error_rad the
full angle, t2_pointing_error_rad what the thesis's angle column matches, error_t1..3_rad,
max_angle_error_rad), and ``growth``: max |ω_c − ω| over the last RATE_WINDOW_S divided by its
max over the same window GROWTH_SPAN_S earlier.
Status ``unstable``: the run reached the case's divergence limit on |ω_c − ω| (it stops there),
or ``growth`` > ``GROWTH_LIMIT`` (an exponential growth of ≥ ln(10)/5 s ≈ 0.46 1/s; the
quasi-static tracking lag of a stable run changes by < 2× over 5 s of the Eq 10 command, whose
periods are ≥ 300 s). Slower growth is not detected by the nonlinear run alone: the linear
closed loop at α = 0 (brm_dyn.control.linear) is also formed for every case, and a case whose run looks
stable but whose linear model is unstable is ``unstable`` with that reason
(``linear_stability``: max Re λ, or max |z| − 1 for a sampled loop; ``linear_critical_gain_N_m``:
the formulation's lowest per-axis critical gain, drawn on the plots).
"""

import dataclasses
import functools
import logging
import math
import os
import sys
import time
from contextlib import contextmanager
from concurrent.futures import BrokenExecutor, Executor, ProcessPoolExecutor, ThreadPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits

from brm_dyn.control.laws import PD_LAW, THESIS_TIME_CONSTANT_S, Controller, Feedforward, SecondOrderFilter
from brm_dyn.errors import ControlInputError, SimulationInputError, SimulationTimeout, check
from brm_dyn.spacecraft.layout import load_layout
from brm_dyn.control.linear import MARGINAL, REFERENCE_GAIN, closed_loop, critical_gains, rk4_step_model
from brm_dyn.plant import (THESIS_PRESET_COUPLING_FRACTION, Plant, fe_plant, max_thesis_coupling_scale,
                           thesis_plant)
from brm_dyn.simulation.scenario import THESIS_DURATION_S, THESIS_INITIAL, THESIS_PROFILE
from brm_dyn.simulation.engagement import RATE_WINDOW_S, StopRule, simulate
from modal_data import read_modal_set
from brm_kernel.atomic import worker_init
from modal_data.modal_set import FREQUENCY_SCALE_ALLOWED, frequency_scale_ok

GROWTH_SPAN_S = 5.0
GROWTH_LIMIT = 10.0
STATUSES = ("stable", "unstable", "failed")
FIGURES_OF_MERIT = ("rate_error_rad_s", "angle_error_rad", "t2_pointing_error_rad", "error_t1_rad", "error_t2_rad",
                    "error_t3_rad", "max_angle_error_rad")


@dataclass(frozen=True)
class ModalSetRef:
    """Which plant a case runs on, by reference (a case pickles small; a worker builds each
    plant once). The thesis set (``transmitter`` None): Figure 17 single-body ω, Figure 14
    coupling × ``coupling_fraction`` of its largest physical size (Figure 14 itself makes
    I_S − Σ CᵀC indefinite, brm_dyn.freefree.thesis_case; the default is the thesis-faithful preset's,
    brm_dyn.plant.thesis_preset_plant). An FE pair: the modal-set JSON files
    ``transmitter`` and ``receiver`` (sets about their attachment points A), the layout TOML
    ``layout`` (default layout if None), the first ``n_modes`` modes of each (all if None).
    Either kind: every ω × ``frequency_scale`` (the thesis's flexibility factor 0.1)."""

    transmitter: str | None = None
    receiver: str | None = None
    frequency_scale: float = 1.0
    coupling_fraction: float = THESIS_PRESET_COUPLING_FRACTION
    n_modes: int | None = None
    layout: str | None = None

    def __post_init__(self):
        check((self.transmitter is None) == (self.receiver is None), SimulationInputError,
              "modal set (transmitter, receiver)", (self.transmitter, self.receiver),
              "both None (the thesis set) or both modal-set JSON paths")
        check(frequency_scale_ok(self.frequency_scale), SimulationInputError, "frequency_scale",
              self.frequency_scale, FREQUENCY_SCALE_ALLOWED)
        check(0 <= self.coupling_fraction < 1, SimulationInputError, "coupling_fraction",
              self.coupling_fraction, "[0, 1) of the largest physical Figure 14 scale")

    @property
    def is_thesis(self) -> bool:
        return self.transmitter is None

    @property
    def label(self) -> str:
        """Short name for tables and plots, e.g. ``thesis (Fig 14 × 0.5 max)`` or ``FE beam ω×0.1``
        (the model part of the transmitter file's name)."""
        if self.is_thesis:
            base = f"thesis (Fig 14 × {self.coupling_fraction:g} max)"
        else:
            stem = os.path.basename(self.transmitter).removesuffix(".json")
            base = "FE " + (stem.split(".", 1)[-1] if "." in stem else stem)
        return base if self.frequency_scale == 1.0 else f"{base} ω×{self.frequency_scale:g}"


@functools.lru_cache(maxsize=16)
def build_plant(ref: ModalSetRef) -> Plant:
    """The Plant of ``ref`` (cached per process: a worker reads each modal set once)."""
    if ref.is_thesis:
        plant = thesis_plant(ref.coupling_fraction * max_thesis_coupling_scale(load_layout(ref.layout)),
                             load_layout(ref.layout))
        if ref.frequency_scale == 1.0:
            return plant
        return dataclasses.replace(plant, omega_tau=plant.omega_tau * ref.frequency_scale,
                                   omega_rho=plant.omega_rho * ref.frequency_scale)
    sets = {b: read_modal_set(p).with_frequency_scale(ref.frequency_scale)
            for b, p in (("transmitter", ref.transmitter), ("receiver", ref.receiver))}
    return fe_plant(sets, load_layout(ref.layout), ref.n_modes)


@dataclass(frozen=True)
class ThesisRow:
    """A printed row of Figures 18–20: targets shown beside ours, never outputs. ``None``
    where the thesis prints nothing (or "0", below its arccos resolution, for the angle)."""

    rate_error_rad_s: float | None
    angle_error_rad: float | None
    status: str  # "stable" | "unstable" as the thesis reads it


@dataclass(frozen=True)
class Case:
    """One simulation of the sweep (SI units).

    ``table``: the figure it belongs to ("18", "19", "20" or any label); ``gain_N_m``,
    ``time_constant_s``: Eq 8 k and τ on every axis; ``compensators``: Eq 19 filters in series,
    the same on every axis, described by ``compensator`` (a label). Formulation: ``feedforward``
    (the Eq 5 term, a brm_dyn.control.laws.Feedforward value; the thesis ran without it),
    ``sample_period_s`` / ``loop_delay_s`` (a zero-order-hold controller; None: continuous),
    ``fixed_step_s`` (classical RK4 of that step; None: simulate's adaptive default at
    ``rtol``/``atol``). The run lasts ``duration_s`` from the thesis's 10 nrad
    (brm_dyn.simulation.scenario.THESIS_INITIAL) under the Eq 10 command; it stops as unstable when
    |ω_c − ω| exceeds ``divergence_rad_s`` and fails after ``timeout_s`` of wall clock.
    ``law`` / ``law_parameters``: the registered control law (brm_dyn.control.laws.register_law;
    default the built-in Eq 8 "pd" with ``time_constant_s``) and its keyword parameters as
    (name, value) pairs, ``gain_N_m`` its gain; the compensators go in series after it.
    ``damping_ratio``: modal damping ζ of every mode (Eq 22's 2ζω η̇, in the run and the linear
    columns; default 0, as the thesis). ``thesis``: the printed row."""

    table: str
    modal_set: ModalSetRef
    gain_N_m: float
    time_constant_s: float = THESIS_TIME_CONSTANT_S
    compensators: tuple = ()
    compensator: str = "none"
    feedforward: str = Feedforward.NONE.value
    sample_period_s: float | None = None
    loop_delay_s: float = 0.0
    fixed_step_s: float | None = None
    duration_s: float = THESIS_DURATION_S
    rtol: float = 1e-8
    atol: float = 1e-14
    divergence_rad_s: float = 1e-2
    timeout_s: float = 300.0
    damping_ratio: float = 0.0
    thesis: ThesisRow | None = None
    law: str = PD_LAW
    law_parameters: tuple = ()

    def __post_init__(self):
        for key in ("gain_N_m", "time_constant_s", "duration_s", "divergence_rad_s", "timeout_s",
                    "sample_period_s", "fixed_step_s"):
            v = getattr(self, key)
            check((v is None and key in ("sample_period_s", "fixed_step_s"))
                  or (isinstance(v, (int, float)) and math.isfinite(v) and v > 0), SimulationInputError,
                  key, v, "a finite number > 0" + (" or None" if key in ("sample_period_s", "fixed_step_s") else ""))
        check(isinstance(self.damping_ratio, (int, float)) and math.isfinite(self.damping_ratio)
              and self.damping_ratio >= 0, SimulationInputError, "damping_ratio", self.damping_ratio,
              "a finite modal damping ratio ≥ 0 (every mode)")
        check(all(isinstance(f, SecondOrderFilter) for f in self.compensators), SimulationInputError,
              "compensators", self.compensators, "a tuple of SecondOrderFilter")
        check(self.feedforward in {f.value for f in Feedforward}, SimulationInputError, "feedforward",
              self.feedforward, f"one of {[f.value for f in Feedforward]}")
        object.__setattr__(self, "law_parameters", tuple(dict(self.law_parameters).items()))

    def controller(self) -> Controller:
        """The case's Controller (brm_dyn.control.laws)."""
        return Controller(self.gain_N_m, self.time_constant_s, self.compensators, Feedforward(self.feedforward),
                          self.sample_period_s, self.loop_delay_s, self.law, self.law_parameters)

    def filter_columns(self) -> dict:
        """ω_z, ω_p (rad/s), ζ_z, ζ_p of the compensators, '/'-joined in series order."""
        keys = ("omega_z", "omega_p", "zeta_z", "zeta_p")
        return {k: "/".join(f"{getattr(f, k):.6g}" for f in self.compensators) for k in keys}


def _stable_or_growing(t, rate_error) -> tuple[str, str, float]:
    """(status, reason, growth) of a run that reached its end (module docstring)."""
    end = t[-1]
    late = np.abs(rate_error[t >= end - RATE_WINDOW_S]).max()
    early_window = (t >= end - GROWTH_SPAN_S - RATE_WINDOW_S) & (t <= end - GROWTH_SPAN_S)
    if not early_window.any():
        return "stable", "", float("nan")
    early = np.abs(rate_error[early_window]).max()
    growth = float(late / early) if early > 0 else float("inf")
    if growth > GROWTH_LIMIT:
        return ("unstable", f"|ω_c − ω| grew ×{growth:.3g} in {GROWTH_SPAN_S:g} s "
                f"(limit ×{GROWTH_LIMIT:g})", growth)
    return "stable", "", growth


def run_case(case: Case) -> dict:
    """Run one case (module docstring) and return {status (one of STATUSES), reason, the figures
    of merit, growth, the linear columns, t_end_s, n_rhs (right-hand-side calls), wall_s}; never
    raises for a case's own failure (bad input, timeout, divergence, any exception): its status
    and reason say what happened."""
    with threadpool_limits(1):  # one BLAS thread per case: the parallelism is across cases
        return _run_case(case)


def _run_case(case: Case) -> dict:
    t0 = time.perf_counter()
    out = {"status": "failed", "reason": "", **dict.fromkeys(FIGURES_OF_MERIT, np.nan), "growth": np.nan,
           "linear_stability": np.nan, "linear_critical_gain_N_m": np.nan, "t_end_s": np.nan, "n_rhs": 0}
    try:
        plant = build_plant(case.modal_set)
        controller = case.controller()
        linear_note = _linear_columns(case, plant, controller, out)
        n_output = int(round(case.duration_s * 100)) + 1  # 10 ms: the windows above are resolved
        r = simulate(plant, controller, THESIS_PROFILE, case.duration_s, THESIS_INITIAL, rtol=case.rtol,
                     atol=case.atol, n_output=n_output, fixed_step_s=case.fixed_step_s,
                     stop=StopRule(case.divergence_rad_s, case.timeout_s), zeta=case.damping_ratio)
        out.update(r.figures_of_merit().as_dict(), t_end_s=float(r.t[-1]), n_rhs=int(r.n_rhs))
        if r.stop_reason:
            status, reason = "unstable", r.stop_reason
        else:
            status, reason, out["growth"] = _stable_or_growing(r.t, r.rate_error_rad_s)
        linear_unstable = out["linear_stability"] > MARGINAL
        if status == "stable" and linear_unstable:
            status, reason = "unstable", (f"the linear closed loop is unstable (stability measure "
                                          f"{out['linear_stability']:+.3g}); the run's growth ×{out['growth']:.3g} "
                                          f"stayed under the limit")
        elif status == "unstable" and out["linear_stability"] <= MARGINAL:
            reason += "; the linear closed loop (α = 0) is stable"
        out.update(status=status, reason="; ".join(filter(None, (reason, linear_note))))
    except SimulationTimeout as e:
        out["reason"] = f"timeout: {e}"
    except Exception as e:  # noqa: BLE001 — one case's failure is a result, the sweep goes on
        out["reason"] = f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"
    out["wall_s"] = time.perf_counter() - t0
    return out


def _linear_columns(case: Case, plant: Plant, controller: Controller, out: dict) -> str:
    """Fill ``out``'s linear columns (brm_dyn.control.linear at α = 0): ``linear_stability`` of this
    case (max Re λ 1/s continuous, max |z| − 1 sampled or with a fixed RK4 step; > 0 unstable)
    and ``linear_critical_gain_N_m`` of its formulation; returns a note if the model failed."""
    try:
        model = closed_loop(plant, controller, zeta=case.damping_ratio)
        if case.fixed_step_s is not None and not model.is_discrete:
            model = rk4_step_model(model, case.fixed_step_s)
        out["linear_stability"] = model.stability_measure()
        out["linear_critical_gain_N_m"] = linear_critical_gain(case)
        return ""
    except Exception as e:  # noqa: BLE001 — the nonlinear run still decides
        return f"linear model: {type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"


def linear_critical_gain(case: Case) -> float:
    """The lowest of the three per-axis critical gains (N·m) of the linear closed loop at α = 0
    (brm_dyn.control.linear.critical_gains: one axis scanned to 1e11, the others at REFERENCE_GAIN) in
    this formulation (a fixed RK4 step counts only without a sample period); inf if every axis
    stays stable, nan if the loop is unstable already at the scan's lowest gain. Cached per process
    on the formulation (the case with the gain and the feedforward taken out)."""
    formulation = dataclasses.replace(case, gain_N_m=REFERENCE_GAIN, feedforward=Feedforward.NONE.value, table="",
                                      thesis=None)
    try:
        hash(formulation)
    except TypeError:  # a law parameter that is not hashable (an array): computed, not cached
        return _formulation_critical_gain.__wrapped__(formulation)
    return _formulation_critical_gain(formulation)


@functools.lru_cache(maxsize=64)
def _formulation_critical_gain(case: Case) -> float:
    step = case.fixed_step_s if case.sample_period_s is None else None
    try:
        return float(np.min(critical_gains(build_plant(case.modal_set), case.controller(), zeta=case.damping_ratio,
                                           integrator_step_s=step)))
    except ControlInputError:  # unstable at k_low: no threshold to draw
        return float("nan")


def case_columns(case: Case) -> dict:
    """The table's description of a case (inputs and the thesis's printed row)."""
    th = case.thesis
    return {"table": case.table, "modal_set": case.modal_set.label, "gain_N_m": case.gain_N_m,
            "time_constant_s": case.time_constant_s, "compensator": case.compensator,
            **case.filter_columns(), "feedforward": case.feedforward,
            "sample_period_s": np.nan if case.sample_period_s is None else case.sample_period_s,
            "loop_delay_s": case.loop_delay_s,
            "fixed_step_s": np.nan if case.fixed_step_s is None else case.fixed_step_s,
            "thesis_status": th.status if th else "",
            "thesis_rate_error_rad_s": th.rate_error_rad_s if th and th.rate_error_rad_s is not None else np.nan,
            "thesis_angle_error_rad": th.angle_error_rad if th and th.angle_error_rad is not None else np.nan,
            **({} if case.law == PD_LAW else {"law": case.law, "law_parameters": repr(dict(case.law_parameters))}),
            **({"modal_damping_ratio": case.damping_ratio} if case.damping_ratio else {})}


TIMING_COLUMNS = ("wall_s",)


def sweep_table(cases, results) -> "pandas.DataFrame":
    """One row per case, in case order: the case's columns, then its result's."""
    import pandas as pd  # on use: building a plant (``simulate``) needs no pandas

    return pd.DataFrame([{**case_columns(c), **r} for c, r in zip(cases, results)])


def default_executor(max_workers: int | None = None) -> ProcessPoolExecutor:
    """A process pool of ``max_workers`` workers (default one per core, os.cpu_count()); each
    drops the caller's output lock and dies with the caller (brm_kernel.atomic.worker_init)."""
    return ProcessPoolExecutor(max_workers=max_workers or os.cpu_count(), initializer=worker_init)


def _isolated(fn, item) -> object:
    """``fn(item)`` in a process of its own: the one item that kills its worker is named."""
    with default_executor(1) as pool:
        try:
            return pool.submit(fn, item).result()
        except BrokenExecutor as e:
            return {"status": "failed", "reason": f"worker process died ({type(e).__name__}: {e})"}


def run_tasks(fn, items, executor: Executor | None = None, *, progress: bool = True, desc: str = "tasks",
              unit: str = "task") -> list:
    """``[fn(item) for item in items]`` on ``executor`` (default: :func:`default_executor`, shut
    down afterwards), in item order; ``fn`` and the items must pickle (a module-level function).
    A progress bar on stderr (``desc``, ``unit``) counts finished items. An item whose future
    fails gets ``{"status": "failed", "reason": ...}`` in its place and the others still return;
    when a worker process dies (a process pool breaks: every pending future fails with it), the
    items it took down are rerun each in a process of its own, so only the one that kills its
    worker stays failed."""
    from tqdm import tqdm

    items = list(items)
    own = executor is None
    executor = default_executor() if own else executor
    results, broken = [None] * len(items), []
    try:
        futures = {executor.submit(fn, item): i for i, item in enumerate(items)}
        bar = tqdm(as_completed(futures), total=len(futures), desc=desc, unit=unit, file=sys.stderr,
                   disable=not progress)
        for f in bar:
            i = futures[f]
            try:
                results[i] = f.result()
            except BrokenExecutor:
                broken.append(i)
            except Exception as e:  # noqa: BLE001 — recorded, the others go on
                results[i] = {"status": "failed", "reason": f"executor: {type(e).__name__}: {e}"}
    finally:
        if own:
            executor.shutdown()
    with ThreadPoolExecutor(max_workers=os.cpu_count()) as threads:
        rerun = sorted(broken)
        for i, r in zip(rerun, threads.map(functools.partial(_isolated, fn), [items[i] for i in rerun])):
            results[i] = r
    return results


def run_sweep(cases, executor: Executor | None = None, *, progress: bool = True) -> "pandas.DataFrame":
    """Run ``cases`` with :func:`run_case` through :func:`run_tasks` (a failed or killed case is
    recorded as failed with the reason) and return :func:`sweep_table` in case order."""
    cases = list(cases)
    return sweep_table(cases, run_tasks(run_case, cases, executor, progress=progress, desc="sweep cases",
                                        unit="case"))


@contextmanager
def dask_executor(address: str, **local_cluster):
    """Yield a ``concurrent.futures`` executor on the Dask distributed cluster at ``address``
    (``local``: a LocalCluster of one single-threaded worker process per core, closed on exit;
    otherwise a scheduler address such as ``tcp://host:8786``). The workers must be able to
    import brm_dyn. ``local_cluster`` overrides the LocalCluster's options (e.g. ``processes=False,
    n_workers=1``). Dask is an optional extra, imported only here."""
    try:
        from distributed import Client
    except ImportError:
        raise ModuleNotFoundError("--dask needs the optional extra 'dask' (pip install -e \".[dask]\"): "
                                  "the package distributed is not installed") from None
    if address == "local":
        options = {"n_workers": os.cpu_count(), "threads_per_worker": 1, "processes": True,
                   "dashboard_address": None, "silence_logs": logging.ERROR, **local_cluster}
        client = Client(**options)
    else:
        client = Client(address)
    try:
        yield client.get_executor(pure=False)
    finally:
        client.close()
