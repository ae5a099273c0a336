"""The two speed targets of issue 21 for ``python -m brm uq`` on this machine (print, not asserted):

- ``scaled``: N = 2000 samples of inputs that need no FE solve (E, ρ_t, ρ_r, spacing, gain) on the
  coarse solid, with the controller (per-axis sampled-data critical gains): target ≤ 60 s;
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
import time
from concurrent.futures import ProcessPoolExecutor

from threadpoolctl import threadpool_limits

from brm.uq.config import UQConfig
from brm.uq.distributions import distribution_from_table
from brm.uq.model import run_study, run_task, tasks
from brm.uq.sampling import design
from brm_dyn.sweeps.sweep import dask_executor

N_BASELINE = 4


def _d(**table):
    return distribution_from_table(table, "bench")


STUDIES = {
    "scaled": (UQConfig(inputs={"E": _d(distribution="lognormal", median=1e8, sigma_ln=0.1),
                                "rho_transmitter": _d(distribution="normal", mean=233.23, std=10.0),
                                "rho_receiver": _d(distribution="normal", mean=100.01, std=5.0),
                                "spacing": _d(distribution="uniform", low=2.8, high=3.4),
                                "gain": _d(distribution="lognormal", median=5e6, sigma_ln=0.5)},
                        samples=2000, seed=1, frequency_scale=0.1,
                        controller={"gain": 5e6, "tau": 0.01, "sample_period": 0.02, "control_modes": 5}), 60.0),
    "geometry": (UQConfig(inputs={"inner_radius": _d(distribution="normal", mean=0.7865, std=0.01),
                                  "outer_radius": _d(distribution="normal", mean=1.18, std=0.01),
                                  "length": _d(distribution="normal", mean=4.0, std=0.05)},
                          samples=200, seed=1), 300.0),
}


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
        t0 = time.perf_counter()
        with ProcessPoolExecutor(os.cpu_count()) as pool:
            table = run_study(cfg, pool, progress=False)
        wall = time.perf_counter() - t0
        n_ok = int((table["status"] == "ok").sum())
        print(f"{name}: N = {cfg.n_evaluations} on the pool: {wall:.1f} s wall (target ≤ {target:g} s: "
              f"{'met' if wall <= target else 'NOT met'}), {n_ok} ok; serial {per * 1e3:.1f} ms per evaluation, "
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
