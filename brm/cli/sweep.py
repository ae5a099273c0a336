"""``python -m brm_dyn sweep``: rerun the thesis's Figure 18, 19 or 20 on every core or on a
Dask cluster, our figures of merit beside the printed ones (brm_dyn.sweeps.sweep, sweep_cases).

    python -m brm_dyn sweep --table 18|19|20|all [--modal-set T.json,R.json | DIR:MODEL ...]
        [--frequency-scales 1,0.1] [--n-modes N] [--layout TOML] [--no-thesis]
        [--feedforward none|transmitter|full] [--sample-period T_s] [--loop-delay D]
        [--fixed-step H] [--duration S] [--timeout S]
        [--workers N | --dask ADDRESS]
        [--quiet] --out DIR

Each table runs on the thesis set and on every FE pair given (``DIR:MODEL`` reads
DIR/transmitter.MODEL.json and DIR/receiver.MODEL.json, as pipeline.py writes them), each FE
pair at every frequency scale. Writes DIR/sweep_fig<table>.csv and .png (brm.report.sweep_output).
Exit codes: 0 every case ran (stable or unstable); 1 a case failed (the tables show which and
why); 2 bad input (one line naming the option; also another sweep writing to DIR); 74 an I/O
or environment failure (output directory, missing optional extra); 70 an internal error (the
traceback in a log file in DIR), as brm_kernel.cli.run_cli.
"""

import argparse
import sys
from pathlib import Path

from brm.cli.common import add_formulation_options, bad_option, fe_pair
from modal_data.modal_set import FREQUENCY_SCALE_ALLOWED, frequency_scale_ok

PROG = "python -m brm_dyn sweep"
MAX_WORKERS = 256  # local processes; each holds a plant and numba's compiled code (~150 MB)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``sweep`` options on the dispatcher's subparser (brm_dyn.__main__)."""
    p.add_argument("--table", required=True, choices=("18", "19", "20", "all"), help="thesis figure to rerun")
    p.add_argument("--modal-set", action="append", default=[], dest="modal_sets", metavar="T.json,R.json|DIR:MODEL",
                   help="an FE pair (transmitter and receiver modal-set JSON); repeatable")
    p.add_argument("--frequency-scales", default="1,0.1",
                   help="comma-separated ω scales for the FE pairs (default 1,0.1: unscaled and the thesis's ×0.1)")
    p.add_argument("--n-modes", type=int, dest="n_modes", help="first N modes of each FE set (default: all)")
    p.add_argument("--layout", help="layout TOML for the FE pairs (default: brm_dyn's default layout)")
    p.add_argument("--no-thesis", action="store_true", help="leave out the thesis set")
    add_formulation_options(p)
    p.add_argument("--damping-ratio", type=float, default=0.0, dest="damping_ratio", metavar="ZETA",
                   help="modal damping ratio ζ of every mode in every case (default 0, as the thesis; a "
                        "modal_damping_ratio column says it when given)")
    p.add_argument("--duration", type=float, default=20.0, help="simulated time per case, s (default 20, the thesis's)")
    p.add_argument("--timeout", type=float, default=300.0, help="wall-clock limit per case, s (default 300)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    g.add_argument("--dask", metavar="ADDRESS", help="a Dask scheduler address, or 'local' for a LocalCluster")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--out", required=True, help="output directory")


def _scales(text: str) -> tuple[float, ...]:
    try:
        scales = tuple(float(s) for s in text.split(","))
    except ValueError:
        scales = ()
    if not scales or not all(frequency_scale_ok(s) for s in scales):
        raise bad_option("--frequency-scales", text, f"comma-separated numbers, each {FREQUENCY_SCALE_ALLOWED}")
    return scales


def _cases(args):
    from brm_dyn.sweeps.sweep import build_plant
    from brm_dyn.sweeps.cases import TABLES, modal_set_refs, table_cases

    from brm_dyn.simulation.engagement import DURATION_RANGE_S

    lo, hi = DURATION_RANGE_S
    if not lo < args.duration <= hi:
        raise bad_option("--duration", args.duration, f"a number {lo:g} < value ≤ {hi:g} s")
    for name, value in (("--timeout", args.timeout), ("--sample-period", args.sample_period),
                        ("--fixed-step", args.fixed_step)):
        if value is not None and not 0 < value < float("inf"):
            raise bad_option(name, value, "a finite number of seconds > 0")
    if not 0 <= args.loop_delay < float("inf") or (args.loop_delay > 0 and args.sample_period is None):
        raise bad_option("--loop-delay", args.loop_delay, "a finite number of seconds ≥ 0, > 0 only with --sample-period")
    if args.workers is not None and not 1 <= args.workers <= MAX_WORKERS:
        raise bad_option("--workers", args.workers, f"an integer 1..{MAX_WORKERS}")
    if args.layout is not None and not Path(args.layout).is_file():
        raise bad_option("--layout", args.layout, "an existing layout TOML file")
    pairs = [fe_pair(s) for s in args.modal_sets]
    ref_options = {k: v for k, v in (("n_modes", args.n_modes), ("layout", args.layout)) if v is not None}
    refs = modal_set_refs(pairs, _scales(args.frequency_scales), **ref_options)
    refs = refs[1:] if args.no_thesis else refs
    if not refs:
        raise bad_option("--no-thesis", True, "at least one --modal-set with --no-thesis")
    for ref in refs:  # every plant is built (and its input checked) before any case runs
        build_plant(ref)
    tables = TABLES if args.table == "all" else (args.table,)
    options = {"feedforward": args.feedforward, "duration_s": args.duration, "timeout_s": args.timeout,
               "sample_period_s": args.sample_period, "loop_delay_s": args.loop_delay,
               "fixed_step_s": args.fixed_step, "damping_ratio": args.damping_ratio}
    return {t: table_cases(t, refs, **options) for t in tables}


def _executor(args, stack):
    from brm_dyn.sweeps.sweep import dask_executor, default_executor

    if args.dask:
        return stack.enter_context(dask_executor(args.dask))
    return stack.enter_context(default_executor(args.workers))


def _run(args, out: Path) -> int:
    from contextlib import ExitStack

    from brm_dyn.sweeps.sweep import run_sweep
    from brm.report.sweep_output import status_summary, write_sweep

    by_table = _cases(args)
    all_cases = [c for cases in by_table.values() for c in cases]
    with ExitStack() as stack:
        table = run_sweep(all_cases, _executor(args, stack), progress=not args.quiet)
    n_failed = 0
    start = 0
    for name, cases in by_table.items():
        df = table.iloc[start:start + len(cases)].reset_index(drop=True)
        start += len(cases)
        csv_path, png_path = write_sweep(df, name, out)
        n_failed += int((df["status"] == "failed").sum())
        print(f"Figure {name}: {csv_path}, {png_path}")
        print(status_summary(df).to_string())
    if n_failed:
        print(f"{PROG}: {n_failed} case(s) failed; see the status and reason columns", file=sys.stderr)
        return 1
    return 0


def main(args) -> int:
    """Run the sweep command (module docstring); returns the exit code (brm_kernel.cli)."""
    from brm.cli.common import run_in_directory
    from brm_kernel.cli import EXIT_IO

    def work(out: Path) -> int:
        try:
            return _run(args, out)
        except ModuleNotFoundError as e:  # an optional extra (--dask) missing: environment
            print(f"{PROG}: environment error: {e}", file=sys.stderr)
            return EXIT_IO

    return run_in_directory(PROG, args.out, work)
