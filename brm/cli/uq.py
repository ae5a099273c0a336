"""``python -m brm uq``: Monte Carlo or Sobol study of how the cantilever frequencies, the
free-free roots over α and the sampled-data critical gains move with uncertain material,
geometry, attachment, layout and controller (brm.uq).

    python -m brm uq --config uq.toml --out DIR [--samples N] [--seed S]
        [--workers N | --dask ADDRESS|local] [--quiet]

The TOML's keys are brm.uq.config's (example: examples/uq.toml); --samples and --seed override
the file's. The configuration is checked whole before any work. Samples run on a local process
pool over every core (--workers N) or on a Dask cluster (--dask ADDRESS, ``local`` for a
LocalCluster): the same table either way for the same seed. Writes DIR/uq_samples.csv,
uq_summary.csv, uq_convergence.csv, uq_sobol.csv (method = "sobol"), uq.md and the plots
(brm.uq.output). Exit codes: 0 every sample ran; 1 a sample failed (uq_samples.csv says why; the
statistics use the others); 2 bad input (one line naming the key, the value and the allowed
range; also another run writing to DIR); 74 an I/O or environment failure (a missing optional
extra); 70 an internal error (traceback in a log file in DIR).
"""

import os
import sys
from pathlib import Path

PROG = "python -m brm uq"


def add_arguments(p) -> None:
    """The ``uq`` options on the dispatcher's subparser (brm.__main__)."""
    p.add_argument("--config", required=True, help="study TOML (keys in brm/uq/config.py; examples/uq.toml)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--samples", type=int, help="N, overriding the file's samples")
    p.add_argument("--seed", type=int, help="seed, overriding the file's seed")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="local worker processes (default: one per core)")
    g.add_argument("--dask", metavar="ADDRESS", help="a Dask scheduler address, or 'local' for a LocalCluster")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _executor(args, stack):
    from concurrent.futures import ProcessPoolExecutor

    from brm_dyn.sweeps.sweep import dask_executor

    if args.dask:
        return stack.enter_context(dask_executor(args.dask))
    return stack.enter_context(ProcessPoolExecutor(max_workers=args.workers or os.cpu_count()))


def _run(cfg, args, out: Path) -> int:
    from contextlib import ExitStack

    from brm.uq import run_study, write_outputs
    from brm.uq.output import study_statistics

    with ExitStack() as stack:
        table = run_study(cfg, _executor(args, stack), progress=not args.quiet)
    paths = write_outputs(out, cfg, table, *study_statistics(cfg, table))
    n_failed = int((table["status"] != "ok").sum())
    print(f"{len(table)} evaluations, {n_failed} failed: {paths[-1]}")
    if n_failed:
        print(f"{PROG}: {n_failed} sample(s) failed; see the status and reason columns of uq_samples.csv",
              file=sys.stderr)
        return 1
    return 0


def main(args) -> int:
    """Run the uq command (module docstring); returns the exit code (brm_kernel.cli)."""
    from brm.uq.config import load_uq_config
    from brm.cli.common import bad_option, run_in_directory
    from brm_kernel.cli import EXIT_IO, run_cli

    def body() -> int:
        cfg = load_uq_config(args.config, args.samples, args.seed)  # whole, before any work
        if args.workers is not None and args.workers < 1:
            raise bad_option("--workers", args.workers, "an integer ≥ 1")

        def work(out: Path) -> int:
            try:
                return _run(cfg, args, out)
            except ModuleNotFoundError as e:  # an optional extra (--dask, SALib) missing: environment
                print(f"{PROG}: environment error: {e}", file=sys.stderr)
                return EXIT_IO

        return run_in_directory(PROG, args.out, work)

    return run_cli(PROG, body)
