"""The main job: regenerate the telescopes' cantilever modes → write modal sets → compare with
the thesis (Figures 12–14, 17) → free-free eigenvalues over the gimbal angle α → report.

    python pipeline.py [--out DIR] [--config FILE] [--models beam,shell,solid]
                       [--mesh coarse|default|fine] [--n-modes N] [--attachment base|side]
                       [--alpha-points N] [--frequency-scale S]
                       [--export op4,dmig,mat,mbdyn,uff,vtu,exudyn|all] [--no-truth] [--quiet]

Exit codes (modal_data.cli): 0 success; 1 a self-check failed (the report is written and shows
which); 2 bad input (one line naming the option or config key; also a second run on a locked
--out); 74 an I/O or environment failure (one line naming the path and the reason); 70 an
internal error (one line and the log file holding the traceback).

The modal directory and the report directory are each replaced in one atomic step
(modal_data.atomic.replaced_directory) under an exclusive lock on --out.
"""

import argparse
import sys
import time
from contextlib import contextmanager
from pathlib import Path

from tqdm import tqdm

from brm_dyn.coupling import compare_coupling
from brm_dyn.fe_case import fe_free_free
from brm_dyn.freefree import default_alpha_grid
from brm_dyn.inertia import rigid_body_from_mass_matrix
from brm_dyn.layout import BODIES, layout_for_bodies
from brm_dyn.plant import fe_plant
from brm_dyn.thesis_case import thesis_free_free, thesis_sensitivity
from brm_dyn.thesis_control import control_study
from brm_report import report, tables
from brm_report.attachment_fit import fit as fit_attachment
from brm_report.config import ConfigError, load_config
from brm_report.inputs import ReportInputs
from brm_report.truth import free_free_truth, solve_times
from fem.attachment import SidePatch, patch_breaks, region_from_config
from fem.calculix_check import calculix_cross_check, ccx_available
from fem.body import HollowCylinder, preset
from fem.modal_export import as_modal_set, fe_matrices
from fem.model import assemble_model, build_mesh, build_model
from fem.modes import cantilever_modes
from fem.scaling import cantilever_modes_shared
from modal_data import read_collection, read_modal_set, write_collection, write_modal_set
from modal_data.atomic import exclusive_lock, replaced_directory
from modal_data.cli import ArgumentParser, run_cli
from modal_data.formats import EXPORT_FORMATS, export, parse_formats
from modal_data.thesis import FIGURE12_NASTRAN_HZ, THESIS_DESCRIPTION, thesis_modal_sets

def parse_args(argv):
    p = ArgumentParser(prog="pipeline.py", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="out", help="output directory (default: out/)")
    p.add_argument("--config", help="TOML file: bodies, meshes, attachment, layout, n_modes, alpha grid, "
                                    "frequency scale (keys in brm_report/config.py)")
    p.add_argument("--models", help="comma-separated element families (default: beam,shell,solid)")
    p.add_argument("--mesh", help="mesh level coarse|default|fine (default: default)")
    p.add_argument("--n-modes", type=int, dest="n_modes", help="cantilever modes per body, 5..50 (default 20)")
    p.add_argument("--attachment", help="base (the z = 0 face, default) or side (a clamped patch on the wall)")
    p.add_argument("--alpha-points", type=int, dest="alpha_points",
                   help="gimbal angles on [0, π] for the free-free sweep (default 181)")
    p.add_argument("--frequency-scale", type=float, dest="frequency_scale",
                   help="multiply every modal ω fed to the dynamics by S (the thesis used 0.1); "
                        "the modal files keep the FE values (default 1)")
    p.add_argument("--export", default="", help=f"also write each FE set as {','.join(EXPORT_FORMATS)} "
                                                "(comma-separated, or all) into OUT/export/ (default: none)")
    p.add_argument("--no-truth", action="store_true", dest="no_truth",
                   help="skip the full FE free-free model of the assembled spacecraft (the n vs 2n convergence "
                        "estimate still runs)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    return p.parse_args(argv)


class Stages:
    """Wall time of each stage, and progress bars on stderr."""

    def __init__(self, quiet: bool):
        self.quiet, self.times = quiet, {}

    @contextmanager
    def stage(self, name: str):
        t0 = time.perf_counter()
        yield
        self.times[name] = self.times.get(name, 0.0) + time.perf_counter() - t0

    def bar(self, items, desc: str):
        return tqdm(items, desc=desc, file=sys.stderr, disable=self.quiet, leave=False)


def make_body(name: str, overrides: dict) -> HollowCylinder:
    base = preset(name).as_dict()
    return HollowCylinder(**{**base, **overrides.get(name, {})})


def run(cfg, exports=()) -> int:
    """The main job on the validated ``cfg``, holding the lock on ``cfg.out``; ``exports``: the
    exchange formats (modal_data.formats) each FE set is also written in. Returns the exit code."""
    try:
        cfg.out.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError) as e:
        raise ConfigError(f"--out = {str(cfg.out)!r} is not allowed: {e.strerror}; allowed: a directory") from None
    with exclusive_lock(cfg.out):
        return _run_locked(cfg, exports)


def _run_locked(cfg, exports) -> int:
    st = Stages(cfg.quiet)
    bodies = {b: make_body(b, cfg.bodies) for b in BODIES}
    region = region_from_config(**cfg.attachment)
    # a side patch's edges become mesh rings and meridians: the patch named is the patch computed
    breaks = patch_breaks(region) if isinstance(region, SidePatch) else {}
    jobs = [(b, m) for b in BODIES for m in cfg.models]
    overrides = ", ".join(f"bodies.{b}.{k} = {v!r}" for b, p in cfg.bodies.items() for k, v in p.items())
    layout = layout_for_bodies({b: rigid_body_from_mass_matrix(bodies[b].rigid_mass_about((0.0, 0.0, 0.0)))
                                for b in BODIES}, cfg.layout, overrides)

    with st.stage("meshing"):
        meshes = {j: build_mesh(bodies[j[0]], j[1], cfg.mesh, **cfg.meshes.get(j[1], {}), **breaks)
                  for j in st.bar(jobs, "meshing")}
    with st.stage("assembly"):
        models = {j: assemble_model(bodies[j[0]], meshes[j], j[1], None if j[1] in cfg.meshes else cfg.mesh)
                  for j in st.bar(jobs, "assembly")}
    with st.stage("eigen solves"):
        results = cantilever_modes_shared(models, region, cfg.n_modes)  # receiver scaled from transmitter
    with st.stage("modal files"):
        with replaced_directory(cfg.out / "modal") as modal_dir:
            names = {j: write_modal_set(modal_dir, as_modal_set(results[j])).name for j in st.bar(jobs, "modal files")}
            write_collection(modal_dir / "thesis.json", THESIS_DESCRIPTION, thesis_modal_sets())
        # everything downstream sees the sets as read back from disk: the file contract is what the dynamics gets
        sets = {j: read_modal_set(cfg.out / "modal" / names[j]) for j in jobs}
        thesis = read_collection(cfg.out / "modal" / "thesis.json")
        if exports:
            with replaced_directory(cfg.out / "export") as export_dir:
                for j, fmt in ((j, fmt) for j in jobs for fmt in exports):
                    if fmt == "exudyn" and models[j].dofs_per_node != 3:
                        continue  # Exudyn's FEMinterface takes 3-DOF nodes: the solid only (README)
                    export(sets[j], fmt, export_dir, fe_matrices=fe_matrices(results[j]) if fmt == "exudyn" else None)

    with st.stage("comparisons"):
        convergence = tables.convergence(
            {m: results[("transmitter", m)] for m in cfg.models}, cfg.mesh,
            lambda m, level: cantilever_modes(build_model(bodies["transmitter"], m, level, **breaks), region,
                                                 cfg.n_modes))
    attachment = None
    if "solid" in cfg.models:
        with st.stage("attachment fit"):
            attachment = fit_attachment(bodies["transmitter"], FIGURE12_NASTRAN_HZ["transmitter"], cfg.mesh,
                                        progress=st.bar)

    calculix = None
    if "solid" in cfg.models and ccx_available():
        with st.stage("CalculiX check"):
            calculix = calculix_cross_check(results[("transmitter", "solid")], sets[("transmitter", "solid")])

    scaled = {j: sets[j].with_frequency_scale(cfg.frequency_scale) for j in jobs}
    alpha = default_alpha_grid(cfg.alpha_points)
    with st.stage("α sweep"):
        freefree = {m: fe_free_free({b: scaled[(b, m)] for b in BODIES}, layout, alpha)
                    for m in st.bar(cfg.models, "α sweep")}
        fig17 = {"with": thesis_free_free([0.0], sets=thesis),
                 "without": thesis_free_free([0.0], with_coupling=False, sets=thesis)}
        sensitivity = thesis_sensitivity()
        coupling = {m: compare_coupling({b: sets[(b, m)] for b in BODIES}, layout) for m in cfg.models}

    with st.stage("control study"):
        control = control_study({f"{m} (ω × {cfg.frequency_scale:g})": fe_plant({b: scaled[(b, m)] for b in BODIES}, layout)
                                 for m in cfg.models})

    with st.stage("free-free truth"):
        truth = {m: free_free_truth({b: models[(b, m)] for b in BODIES}, region, layout, cfg.n_modes, alpha,
                                    cfg.truth_angles_deg if m in cfg.truth_models else (), m)
                 for m in st.bar(cfg.models, "free-free truth")}
    st.times.update(solve_times(truth))

    with st.stage("report"):
        checks = tables.checks(sets, freefree, calculix, truth)
        with replaced_directory(cfg.out / "report") as report_dir:
            report.write(report_dir, ReportInputs(cfg=cfg, sets=sets, convergence=convergence, attachment=attachment,
                                                  freefree=freefree, fig17=fig17, sensitivity=sensitivity,
                                                  coupling=coupling, calculix=calculix, checks=checks,
                                                  times=st.times, layout=layout, control=control, truth=truth))
    failed = checks[checks["status"] == "FAIL"]
    if not cfg.quiet:
        print(tables.timing_summary(st.times), file=sys.stderr)
    print(f"report: {cfg.out / 'report' / 'report.md'}  ({len(checks)} checks, {len(failed)} failed)")
    if len(failed):
        print("self-check failed: " + ", ".join(failed["scope"] + ":" + failed["check"]), file=sys.stderr)
        return 1
    return 0


def main(argv=None) -> int:
    args = parse_args(argv)
    log_dir = args.out if args.out and Path(args.out).is_dir() else None
    return run_cli("pipeline.py", lambda: run(load_config(args), parse_formats(args.export, "--export")),
                   log_dir=log_dir)


if __name__ == "__main__":
    sys.exit(main())
