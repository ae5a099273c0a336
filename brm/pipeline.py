"""The main job as declared stages: cantilever modes → modal files → comparisons with the thesis
(Figures 12–14, 17) → free-free eigenvalues over the gimbal angle α → the studies → report.

Each :class:`Stage` names what it ``needs`` and what it ``makes`` (keys of one results dict); the
run executes :data:`STAGES` in order. The studies (:data:`STUDIES`: ``convergence``,
``attachment-fit``, ``calculix``, ``control``, ``truth``, and ``uq`` where the config has a
``[uq]`` table) may be left out with ``--skip`` or
chosen with ``--only``; a study left out makes None (its report section says it was skipped and
how to run it) and no stage that runs may need it. Options and exit codes: ``brm.cli.run``.

--out holds the run's outputs as one set (brm_kernel.atomic.output_set): OUT/current links to the
run's generation holding modal/, report/ and export/ (OUT/modal etc. are links through it),
swapped in one step under an exclusive lock on --out, so a reader sees the old run or the new
run, never a mix. A file or directory of the user's named modal, report, export or current in
--out is refused (exit 2), never replaced.
"""


import functools
import importlib
import json
import sys
import threading
import time
from concurrent.futures import Future, ProcessPoolExecutor, ThreadPoolExecutor
from contextlib import ExitStack, contextmanager, nullcontext
from dataclasses import dataclass
from typing import Callable
from pathlib import Path

from tqdm import tqdm

from brm_dyn.freefree.coupling import compare_coupling
from brm_dyn.freefree.fe_case import fe_free_free
from brm_dyn.freefree.eigen import default_alpha_grid
from brm_dyn.spacecraft.inertia import rigid_body_from_mass_matrix
from brm_dyn.spacecraft.layout import BODIES, layout_for_bodies
from brm_dyn.plant import fe_plant
from brm_dyn.freefree.thesis_case import thesis_free_free, thesis_sensitivity
from brm.cache import StudyCache, code_version, study_key, without_transient
from brm.report import tables
from brm.report.config import ConfigError
from brm.report.inputs import ReportInputs
from brm.studies.truth import free_free_truth, reference_modes, solve_times
from fem.attachment import SidePatch, patch_breaks, region_from_config
from fem.calculix_check import ccx_available
from fem.body import HollowCylinder, preset
from fem.modal_export import as_modal_set, fe_matrices
from fem.model import assemble_model, build_mesh, build_model
from fem.modes import cantilever_modes
from fem.solver import default_method
from fem.scaling import cantilever_modes_shared, density_scaled_model
from modal_data import read_collection, read_modal_set, write_collection, write_modal_set
from brm_kernel.atomic import exclusive_lock, output_set
from brm_kernel.process import die_with_parent, one_thread_beside_workers, worker_context
from modal_data.formats import FORMATS, export
from brm_kernel.thesis import FIGURE12_NASTRAN_HZ
from modal_data.thesis_sets import THESIS_DESCRIPTION, thesis_modal_sets


class Stages:
    """Wall time of each stage, and progress bars on stderr."""

    def __init__(self, quiet: bool):
        self.quiet, self.times, self.started = quiet, {}, time.perf_counter()

    @contextmanager
    def stage(self, name: str):
        t0 = time.perf_counter()
        yield
        self.times[name] = self.times.get(name, 0.0) + time.perf_counter() - t0

    def bar(self, items, desc: str):
        return tqdm(items, desc=desc, file=sys.stderr, disable=self.quiet, leave=False)


@dataclass(frozen=True)
class Stage:
    """One step of the main job.

    name : the stage's name on the command line (``--skip``/``--only``) and in the report.
    needs : the results it reads (keys made by earlier stages, or ``cfg``, ``exports``, ``timer``).
    makes : the results it returns, in order (a tuple of that length, or one value for one key).
    run : ``run(r) -> values`` with ``r`` the results so far (a dict).
    label : the wall-time table's row for it ('' when it times its own parts).
    study : True when it may be skipped (its results are then None) and its result cached.
    background : True to run it in a worker process (it needs only picklable inputs and does not
        write files), so that it overlaps the stages after it; its results are collected when a
        later stage needs them.
    when : ``when(cfg)``: whether the stage applies to this run at all (False: its results are None
        and no time is recorded), e.g. the attachment fit only where the solid is among the models.
    modules : what ``run`` imports on first use (the heavy study modules are not imported by a run
        that does not use them); a background stage's are imported by the workers' server where
        the pipeline starts it (the CLI starts it earlier with brm.pipeline alone, which imports
        most of them); a stage that waits for background results imports its own while it waits.
    ahead : ``ahead(r) -> dict``, the part of ``run`` that needs only results already made, done
        while the stage waits for background stages (its dict is added to the results; ``run``
        does it itself when it did not wait), e.g. the report's figures."""

    name: str
    needs: tuple
    makes: tuple
    run: Callable
    label: str = ""
    study: bool = False
    when: Callable = lambda cfg: True
    background: bool = False
    modules: tuple = ()
    ahead: Callable | None = None


def make_body(name: str, overrides: dict) -> HollowCylinder:
    base = preset(name).as_dict()
    return HollowCylinder(**{**base, **overrides.get(name, {})})


def _bodies(r):
    cfg = r["cfg"]
    bodies = {b: make_body(b, cfg.bodies) for b in BODIES}
    region = region_from_config(**cfg.attachment)
    # a side patch's edges become mesh rings and meridians: the patch named is the patch computed
    breaks = patch_breaks(region) if isinstance(region, SidePatch) else {}
    jobs = [(b, m) for b in BODIES for m in cfg.models]
    overrides = ", ".join(f"bodies.{b}.{k} = {v!r}" for b, p in cfg.bodies.items() for k, v in p.items())
    layout = layout_for_bodies({b: rigid_body_from_mass_matrix(bodies[b].rigid_mass_about((0.0, 0.0, 0.0)))
                                for b in BODIES}, cfg.layout, overrides)
    return bodies, region, breaks, jobs, layout


def _meshing(r):
    cfg = r["cfg"]
    return {j: build_mesh(r["bodies"][j[0]], j[1], cfg.mesh, **cfg.meshes.get(j[1], {}), **r["breaks"])
            for j in r["timer"].bar(r["jobs"], "meshing")}


def _assembly(r):
    """The FE models; a body that differs from an assembled one only in density is scaled from it."""
    cfg, models = r["cfg"], {}
    for b, m in r["timer"].bar(r["jobs"], "assembly"):
        body, mesh = r["bodies"][b], r["meshes"][(b, m)]
        done = next((k for (_, f), k in models.items() if f == m), None)
        models[(b, m)] = ((done and density_scaled_model(done, body, mesh))
                          or assemble_model(body, mesh, m, None if m in cfg.meshes else cfg.mesh))
    return models


def _eigen_solves(r):
    """(n-mode results, the same solves with the truth's 2n modes or None): one solve serves the
    modal sets and, where the truth runs, its reference synthesis (the first n modes of a 2n-mode
    solve are what an n-mode solve returns)."""
    cfg, models = r["cfg"], r["models"]
    truth = "truth" not in r["skipped"]
    solved = {}
    for m in cfg.models:  # receiver scaled from transmitter
        pair = {j: models[j] for j in r["jobs"] if j[1] == m}
        solved.update(cantilever_modes_shared(
            pair, r["region"], reference_modes(cfg.n_modes, pair.values()) if truth else cfg.n_modes))
    return {j: res.leading(cfg.n_modes) for j, res in solved.items()}, solved if truth else None


def _modal_files(r):
    cfg, jobs, results = r["cfg"], r["jobs"], r["results"]
    modal_dir = r["run_dir"] / "modal"
    modal_dir.mkdir()
    names = {j: write_modal_set(modal_dir, as_modal_set(results[j])).name for j in r["timer"].bar(jobs, "modal files")}
    write_collection(modal_dir / "thesis.json", THESIS_DESCRIPTION, thesis_modal_sets())
    # everything downstream sees the sets as read back from disk: the file contract is what the dynamics gets
    sets = {j: read_modal_set(modal_dir / names[j]) for j in jobs}
    digests = {names[j]: json.loads((modal_dir / names[j]).read_bytes())["content_sha256"] for j in jobs}
    thesis = read_collection(modal_dir / "thesis.json")
    if r["exports"]:
        export_dir = r["run_dir"] / "export"
        export_dir.mkdir()
        for j, fmt in ((j, FORMATS[f]) for j in jobs for f in r["exports"]):
            if r["models"][j].dofs_per_node not in fmt.dofs_per_node:  # e.g. Exudyn: 3-DOF nodes, the solid only
                print(f"export {fmt.name}: {names[j]} skipped — {fmt.name} takes sets of "
                      f"{'/'.join(map(str, fmt.dofs_per_node))} DOF per node, this one has "
                      f"{r['models'][j].dofs_per_node} (README)", file=sys.stderr)
                continue
            export(sets[j], fmt.name, export_dir, fe_matrices=fe_matrices(results[j]) if fmt.needs_fe_model else None,
                   **r["export_options"])
    return sets, thesis, digests


def _convergence(r):
    cfg, bodies, region = r["cfg"], r["bodies"], r["region"]
    return tables.convergence(
        {m: r["results"][("transmitter", m)] for m in cfg.models}, cfg.mesh,
        lambda m, level: cantilever_modes(build_model(bodies["transmitter"], m, level, **r["breaks"]), region,
                                          cfg.n_modes))


def _attachment_fit(r):
    """The fit on its level here; its COMPARISON mesh's solves handed to another worker."""
    from brm.studies.attachment_fit import comparison_jobs, fit_on_level, with_comparison

    body, target, level = r["bodies"]["transmitter"], FIGURE12_NASTRAN_HZ["transmitter"], r["cfg"].mesh
    on_level = fit_on_level(body, target, level, progress=r["timer"].bar)
    return HandOff(comparison_jobs(on_level, target), functools.partial(with_comparison, without_transient(on_level)))


def _calculix(r):
    from fem.calculix_check import calculix_cross_check

    j = ("transmitter", "solid")
    return calculix_cross_check(r["results"][j], r["sets"][j])


def _alpha_sweep(r):
    cfg, sets, layout = r["cfg"], r["sets"], r["layout"]
    scaled = {j: sets[j].with_frequency_scale(cfg.frequency_scale) for j in r["jobs"]}
    alpha = default_alpha_grid(cfg.alpha_points)
    freefree = {m: fe_free_free({b: scaled[(b, m)] for b in BODIES}, layout, alpha)
                for m in r["timer"].bar(cfg.models, "α sweep")}
    fig17 = {"with": thesis_free_free([0.0], sets=r["thesis"]),
             "without": thesis_free_free([0.0], with_coupling=False, sets=r["thesis"])}
    coupling = {m: compare_coupling({b: sets[(b, m)] for b in BODIES}, layout) for m in cfg.models}
    return scaled, alpha, freefree, fig17, thesis_sensitivity(), coupling


def _control(r):
    from brm.studies.thesis_control import control_study

    cfg = r["cfg"]
    return control_study({f"{m} (ω × {cfg.frequency_scale:g})": fe_plant({b: r["scaled"][(b, m)] for b in BODIES},
                                                                        r["layout"])
                          for m in cfg.models})


def _uq(r):
    from brm.uq.stage import main_job_study

    return main_job_study(r)


def _truth(r):
    """The truth per model: the largest model's here, the others' in a worker beside it."""
    cfg, models = r["cfg"], r["models"]

    def study(m):
        return functools.partial(free_free_truth, {b: models[(b, m)] for b in BODIES}, r["region"], r["layout"],
                                 cfg.n_modes, r["alpha"], cfg.truth_angles_deg if m in cfg.truth_models else (), m,
                                 solved={b: r["reference"][(b, m)] for b in BODIES})

    here = max(cfg.models, key=lambda m: sum(models[(b, m)].n_dof for b in BODIES))
    away = {m: r["workers"].submit(study(m)) for m in cfg.models if m != here}
    here_truth = study(here)()
    return {m: here_truth if m == here else away[m].result() for m in cfg.models}


def _report_ahead(r):
    """The report's figures, drawn from the main process's results while the workers finish."""
    from brm.report import report

    inputs = ReportInputs(cfg=r["cfg"], sets=r["sets"], convergence=None, attachment=None, freefree=r["freefree"],
                          fig17=None, sensitivity=None, coupling=r["coupling"], calculix=None, checks=None, times={},
                          layout=r["layout"], truth=r["truth"] or {})
    return {"figures": report.draw_ahead(inputs)}


def _report(r):
    from brm.report import report, web

    cfg = r["cfg"]
    r["timer"].times.update(solve_times(r["truth"] or {}))
    checks = tables.checks(r["sets"], r["freefree"], r["calculix"], r["truth"] or {})
    inputs = ReportInputs(
        cfg=cfg, sets=r["sets"], convergence=r["convergence"], attachment=r["attachment"],
        freefree=r["freefree"], fig17=r["fig17"], sensitivity=r["sensitivity"], coupling=r["coupling"],
        calculix=r["calculix"], checks=checks, times=r["timer"].times, layout=r["layout"], control=r["control"],
        truth=r["truth"] or {}, skipped=r["skipped"], cache_notes=r["cache"].notes, uq=r["uq"],
        figures=r.get("figures", {}))
    report_dir = r["run_dir"] / "report"
    report_dir.mkdir()
    report.write(report_dir, inputs)
    web.write(report_dir, inputs)  # index.html beside report.md, from it and the same inputs
    return checks


STAGES = (
    Stage("bodies", ("cfg",), ("bodies", "region", "breaks", "jobs", "layout"), _bodies),
    Stage("attachment-fit", ("cfg", "bodies"), ("attachment",), _attachment_fit, "attachment fit", study=True,
          when=lambda cfg: "solid" in cfg.models, background=True, modules=("brm.studies.attachment_fit",)),
    Stage("meshing", ("cfg", "bodies", "jobs", "breaks"), ("meshes",), _meshing, "meshing"),
    Stage("assembly", ("cfg", "bodies", "jobs", "meshes"), ("models",), _assembly, "assembly"),
    Stage("eigen-solves", ("cfg", "jobs", "models", "region", "skipped"), ("results", "reference"), _eigen_solves,
          "eigen solves"),
    Stage("modal-files", ("cfg", "jobs", "results", "models", "exports", "export_options", "run_dir"),
          ("sets", "thesis", "set_digests"), _modal_files,
          "modal files"),
    Stage("convergence", ("cfg", "bodies", "region", "breaks", "results"), ("convergence",), _convergence,
          "comparisons", study=True),
    Stage("calculix", ("cfg", "results", "sets"), ("calculix",), _calculix, "CalculiX check", study=True,
          when=lambda cfg: "solid" in cfg.models and ccx_available(), background=True,
          modules=("fem.calculix_check",)),
    Stage("alpha-sweep", ("cfg", "jobs", "sets", "thesis", "layout"),
          ("scaled", "alpha", "freefree", "fig17", "sensitivity", "coupling"), _alpha_sweep, "α sweep"),
    Stage("control", ("cfg", "scaled", "layout"), ("control",), _control, "control study", study=True,
          background=True, modules=("brm.studies.thesis_control",)),
    Stage("uq", ("cfg",), ("uq",), _uq, "uq study", study=True, when=lambda cfg: cfg.uq is not None,
          background=True, modules=("brm.uq.stage",)),
    Stage("truth", ("cfg", "models", "reference", "region", "layout", "alpha", "workers"), ("truth",), _truth,
          "free-free truth",
          study=True),
    Stage("report", ("cfg", "sets", "freefree", "fig17", "sensitivity", "coupling", "convergence", "attachment",
                     "calculix", "control", "truth", "uq", "skipped", "cache", "run_dir"), ("checks",), _report,
          "report", modules=("brm.report.report", "brm.report.web"), ahead=_report_ahead),
)
STUDIES = tuple(s.name for s in STAGES if s.study)


def run(cfg, exports=(), export_options: dict | None = None) -> int:
    """The main job on the validated ``cfg``, holding the lock on ``cfg.out``; ``exports``: the
    exchange formats (modal_data.formats) each FE set is also written in, with ``export_options``
    (modal_data.formats.export's damping_ratio, layout, units). Returns the exit code."""
    try:
        cfg.out.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError) as e:
        raise ConfigError(f"--out = {str(cfg.out)!r} is not allowed: {e.strerror}; allowed: a directory") from None
    with exclusive_lock(cfg.out), output_set(cfg.out, entries=OUTPUTS) as run_dir:
        timer, checks = _run_locked(cfg, exports, export_options or {}, run_dir)
    failed = checks[checks["status"] == "FAIL"]
    if not cfg.quiet:
        print(tables.timing_summary(timer.times), file=sys.stderr)
        print(f"elapsed: {time.perf_counter() - timer.started:.1f} s (the background stages overlap the others)",
              file=sys.stderr)
    print(f"report: {cfg.out / 'report' / 'report.md'}  ({len(checks)} checks, {len(failed)} failed)")
    if len(failed):
        print("self-check failed: " + ", ".join(failed["scope"] + ":" + failed["check"]), file=sys.stderr)
        return 1
    return 0


OUTPUTS = ("modal", "report", "export")  # the run's directories in OUT (links through OUT/current)


def run_stages(results: dict, stages=STAGES) -> dict:
    """Run ``stages`` in order on ``results`` (which holds what the first ones need: ``cfg``,
    ``exports``, ``timer``, ``skipped`` (studies left out) and ``cache`` (a brm.cache.StudyCache)),
    adding what each makes; a study whose inputs are unchanged is read from the cache instead, a
    background stage runs in a worker process while the stages after it run here (this process's
    BLAS and OpenMP pools on one thread from the first job handed to a worker, as the workers':
    brm_kernel.process.WORKER_THREADS). Returns ``results``."""
    timer, cache, code, pending = results["timer"], results["cache"], None, {}
    background = [st for st in stages if st.background and st.name not in results["skipped"] and st.when(results["cfg"])]
    with _Workers(background) as workers:
        results["workers"] = workers  # for a stage that hands part of its work to them
        for st in stages:
            waits = [bg for bg in pending if set(bg.makes) & set(st.needs)]
            if any(not pending[bg][0].done() for bg in waits):
                for name in st.modules:  # while the workers finish: the stage's imports, and what it can do ahead
                    importlib.import_module(name)
                if st.ahead is not None:
                    results.update(st.ahead(results))
            for bg in waits:
                _collect(bg, pending.pop(bg), results)
            missing = [n for n in st.needs if n not in results]
            assert not missing, f"stage {st.name} needs {missing}, which no earlier stage makes"
            if st.name in results["skipped"] or not st.when(results["cfg"]):
                results.update(dict.fromkeys(st.makes))
                continue
            key = None
            if st.study:
                code = code or code_version()
                key = study_key(st.name, results["cfg"], results.get("set_digests", {}), default_method(), code)
                hit, values = cache.load(st.name, key)
                if hit:
                    _store(st, values, results)
                    timer.times[st.label] = 0.0
                    continue
            if st.background:
                pending[st] = (workers.submit_stage(st.run, {n: results[n] for n in st.needs}), key)
                continue
            with timer.stage(st.label) if st.label else nullcontext():
                values = st.run(results)
            if key is not None:
                cache.store(st.name, key, values)
            _store(st, values, results)
        for bg in list(pending):
            _collect(bg, pending.pop(bg), results)
    results.pop("workers")
    return results


def _store(st: Stage, values, results: dict) -> None:
    results.update(zip(st.makes, values if len(st.makes) > 1 else (values,)))


@dataclass(frozen=True)
class HandOff:
    """What a background stage's ``run`` may return to hand part of its work to the other
    workers: ``jobs``, picklable callables of no argument, each run in a worker as soon as the
    stage's own part returns, and ``finish(*their results, in order) -> the stage's values``,
    run in this process when the last is done (picklable too: it comes from the worker)."""

    jobs: tuple
    finish: Callable


def _collect(st: Stage, job, results: dict) -> None:
    future, key = job
    values, seconds = future.result()
    results["timer"].times[st.label] = seconds
    if key is not None:
        results["cache"].store(st.name, key, values)
    _store(st, values, results)


def _in_worker(run: Callable, needs: dict):
    """A background stage in a worker process: (its values, its wall time in s)."""
    t0 = time.perf_counter()
    values = run({**needs, "timer": Stages(quiet=True)})
    return without_transient(values), time.perf_counter() - t0


def _job_in_worker(job: Callable):
    """A HandOff's job in a worker process: its result, without live solver objects."""
    return without_transient(job())


class _Workers:
    """The worker processes of ``stages`` (the background stages that run), started on first use
    from a server started on entry, which imports brm.pipeline and the stages' ``modules`` while
    the first stages run here; stopped (their queued work cancelled) when the run leaves, however
    it leaves; on Linux each worker is also killed when this process dies. From the first job
    handed to them until then, this process's thread pools run on one thread, as theirs
    (brm_kernel.process.one_thread_beside_workers)."""

    def __init__(self, stages):
        self.preload = [__name__, *(m for st in stages for m in st.modules)] if stages else []
        self.pool = self.context = None
        self.beside, self.limited = ExitStack(), False  # the one-thread limit, once a job is handed over
        # hands each job to the pool: a worker's start waits for the server's imports, this process need not
        self.submitter = ThreadPoolExecutor(max_workers=1)

    def submit(self, fn, *args) -> Future:
        """A Future of ``fn(*args)`` run in a worker (the first submission comes from this
        process's main thread: a stage's, or a background stage's own part)."""
        if not self.limited:
            self.beside.enter_context(one_thread_beside_workers())
            self.limited = True
        job = Future()

        def hand_over():
            try:
                if self.pool is None:
                    self.pool = ProcessPoolExecutor(max_workers=2, mp_context=self.context, initializer=die_with_parent)
                done = self.pool.submit(fn, *args)
            except BaseException as e:  # e.g. BrokenProcessPool: the stage that needs the job raises it
                job.set_exception(e)
                return
            done.add_done_callback(lambda f: job.cancel() if f.cancelled() else
                                   job.set_exception(f.exception()) if f.exception() else job.set_result(f.result()))

        self.submitter.submit(hand_over)
        return job

    def submit_stage(self, run: Callable, needs: dict) -> Future:
        """A Future of (values, wall s) of a background stage: ``run`` in a worker, then the jobs
        of a HandOff it returns, each in a worker, and the HandOff's finish here (the wall time:
        the stage's own part, plus from its end to the finish)."""
        out = Future()

        def fail(e):
            if not out.done():
                out.set_exception(e)

        def own_part_done(f):
            try:
                values, seconds = f.result()
            except BaseException as e:
                return fail(e)
            if not isinstance(values, HandOff):
                return out.set_result((values, seconds))
            t0, lock = time.perf_counter(), threading.Lock()
            try:
                jobs = [self.submit(_job_in_worker, job) for job in values.jobs]
            except BaseException as e:  # e.g. the run is leaving: the stage fails, not this thread
                return fail(e)
            left = [len(jobs)]

            def finish():
                try:
                    out.set_result((values.finish(*[j.result() for j in jobs]), seconds + time.perf_counter() - t0))
                except BaseException as e:
                    fail(e)

            if not jobs:
                return finish()

            def job_done(_):
                with lock:
                    left[0] -= 1
                    if left[0]:
                        return
                finish()

            for j in jobs:
                j.add_done_callback(job_done)

        self.submit(_in_worker, run, needs).add_done_callback(own_part_done)
        return out

    def __enter__(self):
        # here on the main thread (it sets the server's environment): a server already running is reused
        self.context = worker_context(self.preload)
        return self

    def __exit__(self, *exc):
        self.submitter.shutdown(wait=True)
        if self.pool is not None:
            if exc[0] is not None:  # leaving on an error or Ctrl-C: a running job is not waited for
                for process in list(self.pool._processes.values()):  # no public call for it (3.11)
                    process.kill()
            # waited for even then (the killed workers end at once): the pool's own exit hook would
            # otherwise write to its closed wake-up pipe when this process ends
            self.pool.shutdown(wait=True, cancel_futures=True)
        self.beside.close()
        return False


def _run_locked(cfg, exports, export_options: dict, run_dir: Path) -> tuple:
    """(timer, checks table) of the stages, writing into the new generation ``run_dir``."""
    timer = Stages(cfg.quiet)
    r = run_stages({"cfg": cfg, "exports": tuple(exports), "export_options": export_options, "timer": timer,
                    "skipped": cfg.skip, "cache": StudyCache(cfg.out, enabled=cfg.use_cache), "run_dir": run_dir})
    return timer, r["checks"]
