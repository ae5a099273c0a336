"""The two speed targets of issue 21 for ``python -m brm uq`` on this machine (print, not asserted):

- ``scaled``: examples/uq_scaled.toml, N = 2000 samples of inputs that need no FE solve (E, ρ_t,
  ρ_r, spacing, gain) on the coarse solid, with the controller (per-axis sampled-data critical
  gains, the control bandwidth): target ≤ 60 s;
- ``geometry``: N = 200 samples of R_i, R_o, L, each an FE solve of the coarse solid (no
  controller: the FE cost is the subject): target ≤ 5 min on the process pool.

Each study runs on a process pool over every core (optionally also on a Dask LocalCluster, the
tables compared). The baseline, in the same script: the serial time of a few evaluations of the
same study in this process (one BLAS thread, as the workers), so the printed ratio
wall / (N × serial per evaluation) is the pool's share of serial time (0.5 is perfect on 2
cores) and is less sensitive to the machine's load than the wall time.

Run: nice -n 5 python bench/uq_speed.py [--study scaled|geometry|both] [--dask local]
"""

import argparse
import dataclasses
import os
import resource
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from threadpoolctl import threadpool_limits

from brm.uq.config import UQConfig, load_uq_config
from brm.uq.distributions import distribution_from_table
from brm.uq.model import run_study, run_task, tasks
from brm.uq.sampling import design
from brm_dyn.sweeps.sweep import dask_executor

N_BASELINE = 4
REPO = Path(__file__).resolve().parents[1]


def _d(**table):
    return distribution_from_table(table, "bench")


STUDIES = {
    "scaled": (load_uq_config(REPO / "examples" / "uq_scaled.toml"), 60.0),
    "geometry": (UQConfig(inputs={"inner_radius": _d(distribution="normal", mean=0.7865, std=0.01),
                                  "outer_radius": _d(distribution="normal", mean=1.18, std=0.01),
                                  "length": _d(distribution="normal", mean=4.0, std=0.05)},
                          samples=200, seed=1), 300.0),
}


def _cpu_seconds() -> float:
    """User + system CPU time of this process and of its reaped children (s)."""
    me, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + children.ru_utime + children.ru_stime


def _serial_per_evaluation(cfg: UQConfig) -> float:
    """Seconds per evaluation, serial in this process (the baseline)."""
    small = dataclasses.replace(cfg, samples=N_BASELINE)
    work = tasks(small, design(small.inputs, small.samples, small.method, small.seed))
    t0 = time.perf_counter()
    with threadpool_limits(1):
        for task in work:
            run_task(task)
    return (time.perf_counter() - t0) / N_BASELINE


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", choices=("scaled", "geometry", "both"), default="both")
    ap.add_argument("--dask", help="also run on this Dask cluster ('local': a LocalCluster) and compare")
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} (a shared machine: timings are noisy)")
    for name in (("scaled", "geometry") if args.study == "both" else (args.study,)):
        cfg, target = STUDIES[name]
        per = _serial_per_evaluation(cfg)
        t0, c0 = time.perf_counter(), _cpu_seconds()
        with ProcessPoolExecutor(os.cpu_count()) as pool:
            table = run_study(cfg, pool, progress=False)
        wall, cpu = time.perf_counter() - t0, _cpu_seconds() - c0  # the pool's workers are reaped by now
        n_ok = int((table["status"] == "ok").sum())
        print(f"{name}: N = {cfg.n_evaluations} on the pool: {wall:.1f} s wall (target ≤ {target:g} s: "
              f"{'met' if wall <= target else 'NOT met'}), {cpu:.1f} s CPU (this process and its workers), "
              f"{n_ok} ok; serial {per * 1e3:.1f} ms per evaluation, "
              f"so wall / serial total = {wall / (per * cfg.n_evaluations):.2f} "
              f"(0.5 = perfect on 2 cores); load average now {os.getloadavg()[0]:.1f}")
        if args.dask:
            t0 = time.perf_counter()
            with dask_executor(args.dask) as ex:
                other = run_study(cfg, ex, progress=False)
            print(f"{name}: Dask {args.dask}: {time.perf_counter() - t0:.1f} s wall, table identical to the pool's: "
                  f"{other.equals(table)}")


if __name__ == "__main__":
    main()
