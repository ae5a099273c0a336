"""The full Figure 18–20 sweep (brm_dyn.sweeps.cases) on the thesis set: serial in this process
against a process pool over every core (and optionally a Dask LocalCluster), same cases. Prints
the wall time of each, the speed-up, the status counts, and checks the tables are identical
(timing columns aside). Target (issue 14): the pool run ≤ 2 min on a 2-core machine.

Run: python bench/sweep_speed.py [--dask local|ADDRESS] [--no-serial]
"""

import argparse
import os
import time

import pandas as pd

from brm_dyn.sweeps.sweep import TIMING_COLUMNS, dask_executor, default_executor, run_case, sweep_table, run_sweep
from brm_dyn.sweeps.cases import TABLES, modal_set_refs, table_cases
from brm.report.sweep_output import status_summary


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dask", help="also run on this Dask cluster ('local': a LocalCluster)")
    ap.add_argument("--no-serial", action="store_true", help="skip the serial baseline")
    args = ap.parse_args()
    cases = [c for t in TABLES for c in table_cases(t, modal_set_refs())]
    print(f"{len(cases)} cases (Figures 18–20, thesis set), {os.cpu_count()} cores")
    tables = {}
    if not args.no_serial:
        t0 = time.perf_counter()
        tables["serial"] = sweep_table(cases, [run_case(c) for c in cases])
        tables["serial"].attrs["wall_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    with default_executor() as pool:
        tables["pool"] = run_sweep(cases, pool)
    tables["pool"].attrs["wall_s"] = time.perf_counter() - t0
    if args.dask:
        t0 = time.perf_counter()
        with dask_executor(args.dask) as ex:
            tables["dask"] = run_sweep(cases, ex)
        tables["dask"].attrs["wall_s"] = time.perf_counter() - t0
    base = tables.get("serial", tables["pool"])
    for name, df in tables.items():
        speedup = base.attrs["wall_s"] / df.attrs["wall_s"]
        same = df.drop(columns=list(TIMING_COLUMNS)).equals(base.drop(columns=list(TIMING_COLUMNS)))
        print(f"{name:>7}: {df.attrs['wall_s']:7.1f} s wall, speed-up ×{speedup:.2f} against "
              f"{'serial' if 'serial' in tables else 'pool'}, table identical: {same}, "
              f"sum of per-case wall {df['wall_s'].sum():.1f} s")
    print(status_summary(tables["pool"]).to_string())
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(tables["pool"][["table", "gain_N_m", "compensator", "status", "rate_error_rad_s",
                              "thesis_rate_error_rad_s", "angle_error_rad", "wall_s"]].to_string())


if __name__ == "__main__":
    main()
