"""Assembly and cantilever-solve time against DOF count, per element family and factorization,
with CalculiX (``ccx``, C3D20) on the same hex20 mesh as the baseline run in this same script.

Each configuration runs in a fresh subprocess so its peak memory (ru_maxrss) is its own.
Target (issue 2): the ~90 000-DOF hex20 solid, 10 modes, assembled and solved in ≤ 10 s and
≤ 4 GiB on this 2-core machine (where CalculiX takes ~40 s: ≈ 0.25× CalculiX). Prints a table
of times and ratios; asserts nothing.

Usage: python bench/solver_speed.py [--quick | --target N | --lu N | --mixed N]
  --quick     the two smaller meshes of each family
  --target N  only the target mesh: N rounds of CalculiX and each fast method (``auto``, with
              the factorization it used printed, then ``pardiso`` and ``cholmod`` where installed;
              in an order that rotates from round to round), interleaved
              so that every ratio compares runs minutes apart (this machine's speed drifts up
              to 2× over an hour); prints each round and the median ratio
  --lu N      the plain install's path, old (SuperLU minimum degree, ARPACK shift-invert: the
              fallback, forced by BLOCK_MAX_STEPS = 0) against SuperLU minimum degree with block
              Lanczos in the M inner product, and against the new path (nested dissection,
              block Lanczos), N interleaved rounds on the default and fine solids and the
              90 240-DOF target (20, 20 and 10 modes): wall and process-CPU times of the
              factorization + solve, ratios old / each, the largest frequency difference
  --mixed N   PARDISO in double against ``auto`` (on the target with MKL: fem.solver's
              pardiso-auto, mixed precision) on the target, no CalculiX: N interleaved rounds in fresh processes, per method the
              phases' wall and CPU, system time, peak memory, the self-checks' values, the
              frequencies' largest difference and the median solve ratio auto / double
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

from fem.solver import available_methods

CASES = {
    "beam": [{"n_elements": n} for n in (40, 160, 640)],
    "shell": [{"n_theta": 16, "n_z": 8}, {"n_theta": 32, "n_z": 16}, {"n_theta": 64, "n_z": 32}],
    "solid": [{"n_theta": 32, "n_r": 2, "n_z": 12}, {"n_theta": 48, "n_r": 3, "n_z": 16},
              {"n_theta": 64, "n_r": 4, "n_z": 24}, {"n_theta": 64, "n_r": 4, "n_z": 28}],
}
TARGET = {"n_theta": 64, "n_r": 4, "n_z": 24}  # 90 240 DOF, the issue's ~90 000 (and PERF-NOTES' mesh)
# ``auto`` as a user gets it (its result names the factorization used), then the explicit methods
# but the one auto resolves to and scipy's default ordering
METHODS = ("auto",) + tuple(m for m in available_methods() if m not in ("pardiso-auto", "superlu-colamd"))

CHILD = r"""
import json, resource, sys, time
import fem.modes
import fem.solver
from fem.body import transmitter
from fem.checks import self_checks
from fem.model import build_model
from fem.modes import cantilever_modes
family, counts, method, n_modes, arpack = sys.argv[1], json.loads(sys.argv[2]), sys.argv[3], int(sys.argv[4]), sys.argv[5] == "arpack"
if arpack:
    fem.solver.BLOCK_MAX_STEPS = 0  # straight to the ARPACK fallback: the SuperLU path before block Lanczos
phases = {}


def timed(name, fn):  # wall and process-CPU (all threads) time of each call of a solve phase
    def run(*args, **kwargs):
        w, c = time.perf_counter(), time.process_time()
        try:
            return fn(*args, **kwargs)
        finally:
            old = phases.get(name, (0.0, 0.0))
            phases[name] = (old[0] + time.perf_counter() - w, old[1] + time.process_time() - c)
    return run


fem.modes.factorize = timed("factorize", fem.modes.factorize)
fem.modes.lowest_modes = timed("eigen", fem.modes.lowest_modes)
t0, c0 = time.perf_counter(), time.process_time()
model = build_model(transmitter(), family, **counts)
t1, c1 = time.perf_counter(), time.process_time()
res = cantilever_modes(model, n_modes=n_modes, factor_method=method)
t2, c2 = time.perf_counter(), time.process_time()
usage = resource.getrusage(resource.RUSAGE_SELF)
checks = {name: c["value"] for name, c in self_checks(res).items()}  # after the clock: not timed
print(json.dumps({"n_dof": model.n_dof, "assemble": t1 - t0, "solve": t2 - t1, "cpu": c2 - c0, "solve_cpu": c2 - c1,
                  "phases": phases, "f1": res.frequencies_hz[0], "f": res.frequencies_hz.tolist(),
                  "sys": usage.ru_stime, "peak_gib": usage.ru_maxrss / 2**20, "checks": checks,
                  "used": res.factor_method}))
"""


def run_case(family, counts, method, n_modes=10, arpack=False):
    out = subprocess.run([sys.executable, "-c", CHILD, family, json.dumps(counts), method, str(n_modes),
                          "arpack" if arpack else "block"], capture_output=True, text=True, check=False)
    if out.returncode != 0:
        return {"error": out.stderr.strip().splitlines()[-1]}
    return json.loads(out.stdout.strip().splitlines()[-1])


def run_calculix(counts):
    """(wall s, process CPU s of ccx and its threads, peak GiB) of ccx on the same base-clamped
    hex20 mesh, 10 modes."""
    from fem.attachment import BaseRegion
    from fem.body import transmitter
    from fem.model import build_mesh
    from modal_data.formats.calculix import write_calculix_deck

    body = transmitter()
    mesh = build_mesh(body, "solid", **counts)
    with tempfile.TemporaryDirectory() as d:
        write_calculix_deck(os.path.join(d, "tube.inp"), mesh.points, mesh.cells, body.as_dict(),
                            BaseRegion().select(mesh), 10)
        t0 = time.perf_counter()
        proc = subprocess.Popen(["ccx", "tube"], cwd=d, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                env={**os.environ, "OMP_NUM_THREADS": "2"})
        # wait4 gives this child's own peak (RUSAGE_CHILDREN would be the max over all children)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        if status != 0:
            raise RuntimeError(f"ccx failed with status {status}")
        peak = usage.ru_maxrss / 2**20
    return wall, usage.ru_utime + usage.ru_stime, peak


def main(quick: bool) -> None:
    print(f"{'family':6s} {'counts':38s} {'method':12s} {'n_dof':>7s} {'assemble s':>10s} {'solve s':>8s} "
          f"{'total s':>8s} {'peak GiB':>8s}  f1 Hz  (factorization used)")
    totals = {}
    for family, ladder in CASES.items():
        for counts in ladder[: 2 if quick else None]:
            for method in METHODS:
                r = run_case(family, counts, method)
                if "error" in r:
                    print(f"{family:6s} {counts!s:38s} {method:12s} unavailable: {r['error']}")
                    continue
                total = r["assemble"] + r["solve"]
                totals[(family, json.dumps(counts), method)] = total
                print(f"{family:6s} {counts!s:38s} {method:12s} {r['n_dof']:7d} {r['assemble']:10.2f} "
                      f"{r['solve']:8.2f} {total:8.2f} {r['peak_gib']:8.2f}  {r['f1']:.5f}  ({r['used']})", flush=True)
    if shutil.which("ccx"):
        counts = CASES["solid"][1] if quick else TARGET
        wall, _, peak = run_calculix(counts)
        print(f"\nCalculiX ccx, same hex20 mesh {counts}: {wall:.1f} s wall, peak {peak:.2f} GiB")
        for method in METHODS:
            ours = totals.get(("solid", json.dumps(counts), method))
            if ours:
                print(f"  ours ({method}) / CalculiX = {ours / wall:.2f}")
    else:
        print("\nccx not on PATH: no CalculiX baseline")


def target(rounds: int) -> None:
    """N interleaved rounds on the target mesh. Besides the wall times (what the target is about),
    each side's process CPU time (all threads) and the load average when the round started: other
    jobs on this shared machine slow ccx and us by different factors, so a wall ratio that moves
    while the CPU ratio stays is the machine, not the code. The order of the runs rotates from
    round to round: on this VM the first large run after another process or a pause pays 1–2 s
    of first touches of memory that the later ones do not (docs/MEASUREMENTS.md), so no side
    always takes that place."""
    counts = TARGET
    fast = [m for m in METHODS if m in ("auto", "pardiso", "cholmod")]
    ratios = {m: [] for m in fast}
    cpu_ratios = {m: [] for m in fast}
    used = {m: set() for m in fast}  # the factorizations each one reported
    print(f"target mesh {counts}, {os.cpu_count()} cores: assemble + solve (s), peak (GiB), ratio to CalculiX in "
          f"the same round (wall; process CPU in brackets), our phases factorize / eigen as wall (CPU) s")
    sides = ["ccx"] + fast
    for k in range(rounds):
        load = os.getloadavg()[0]
        order = sides[k % len(sides):] + sides[:k % len(sides)]
        runs = {m: run_calculix(counts) if m == "ccx" else run_case("solid", counts, m) for m in order}
        wall, cpu, peak = runs["ccx"]
        line = (f"round {k + 1} (load {load:.1f}, order {', '.join(order)}): CalculiX {wall:.1f} s ({cpu:.1f} s CPU) "
                f"{peak:.2f} GiB")
        for m in fast:
            r = runs[m]
            if "error" in r:
                line += f" | {m} failed: {r['error']}"
                continue
            total = r["assemble"] + r["solve"]
            ratios[m].append(total / wall)
            cpu_ratios[m].append(r["cpu"] / cpu)
            split = " / ".join(f"{w:.2f} ({c:.2f})" for w, c in (r["phases"][p] for p in ("factorize", "eigen")))
            used[m].add(r["used"])
            name = f"{m} [{r['used']}]" if m == "auto" else m
            line += (f" | {name} {r['assemble']:.2f} + {r['solve']:.2f} = {total:.2f} s ({r['cpu']:.1f} s CPU) "
                     f"{r['peak_gib']:.2f} GiB {total / wall:.2f}x ({r['cpu'] / cpu:.2f}x); {split}")
        print(line, flush=True)
    for m, rs in ratios.items():
        if rs:
            name = f"{m} ({', '.join(sorted(used[m]))})" if m == "auto" else m
            print(f"{name}: median ratio {sorted(rs)[len(rs) // 2]:.2f}x CalculiX wall, "
                  f"{sorted(cpu_ratios[m])[len(rs) // 2]:.2f}x CPU (target 0.25x wall)")


def lu_old_new(rounds: int) -> None:
    cases = [({"level": "default"}, 20), ({"level": "fine"}, 20), (TARGET, 10)]
    variants = [("superlu-mmd", True), ("superlu-mmd", False), ("superlu-nd", False)]
    names = ["mmd+arpack (old)", "mmd+block", "nd+block (new)"]
    print("SuperLU cantilever solve (factorization + eigen solve + Φ_R), each in a fresh process; "
          "wall s / process-CPU s, ratio old / variant in wall and CPU")
    for counts, n in cases:
        ratios = {name: ([], []) for name in names[1:]}
        for k in range(rounds):
            runs = [run_case("solid", counts, method, n, arpack=arpack) for method, arpack in variants]
            bad = [r["error"] for r in runs if "error" in r]
            if bad:
                print(f"solid {counts}: {bad[0]}")
                break
            old = runs[0]
            line = f"solid {counts!s:34s} {old['n_dof']:6d} DOF {n} modes, round {k + 1}:"
            for name, r in zip(names, runs):
                m = min(len(old["f"]), len(r["f"]))
                df = max(abs(a / b - 1) for a, b in zip(r["f"][:m], old["f"][:m]))
                line += f" | {name} {r['solve']:.2f} / {r['solve_cpu']:.2f} s, {r['peak_gib']:.2f} GiB"
                if r is not old:
                    ratios[name][0].append(old["solve"] / r["solve"])
                    ratios[name][1].append(old["solve_cpu"] / r["solve_cpu"])
                    line += f", ×{ratios[name][0][-1]:.2f} / ×{ratios[name][1][-1]:.2f}, max |Δf|/f {df:.1e}"
            print(line, flush=True)
        for name, (wall, cpu) in ratios.items():
            if wall:
                print(f"  {name}: median old / it {sorted(wall)[len(wall) // 2]:.2f} wall, "
                      f"{sorted(cpu)[len(cpu) // 2]:.2f} CPU")


def mixed(rounds: int) -> None:
    """PARDISO in double against ``auto`` (``pardiso-auto``: mixed precision there) on the target, 10 modes,
    rounds interleaved in fresh processes, the order alternating (the first large process after a
    pause pays its memory's first touches, docs/MEASUREMENTS.md): per method the assembly, the
    solve (factorization, eigen phase, the rest: Φ_R and Eq 13), process CPU and system time,
    peak memory and the self-checks' values; the frequencies' largest difference; the medians of
    the solve's ratio auto / double."""
    pair = ("pardiso", "auto")
    print(f"target mesh {TARGET}: assemble + solve = factorize + eigen + rest, wall (CPU) s; system s; peak GiB")
    ratios = ([], [])
    for k in range(rounds):
        order = pair if k % 2 == 0 else pair[::-1]
        load = os.getloadavg()[0]
        runs = {m: run_case("solid", TARGET, m) for m in order}
        bad = [f"{m}: {r['error']}" for m, r in runs.items() if "error" in r]
        if bad:
            print(f"round {k + 1}: {'; '.join(bad)}")
            return
        df = max(abs(a / b - 1) for a, b in zip(runs[pair[1]]["f"], runs[pair[0]]["f"]))
        print(f"round {k + 1} (load {load:.1f}, order {', '.join(order)}): auto used {runs['auto']['used']}; "
              f"max |Δf|/f auto − double {df:.1e}")
        for m in pair:
            r = runs[m]
            (fw, fc), (ew, ec) = r["phases"]["factorize"], r["phases"]["eigen"]
            checks = ", ".join(f"{name} {value:.2g}" for name, value in r["checks"].items())
            print(f"  {m:13s} {r['assemble']:.2f} + {r['solve']:.2f} = {fw:.2f} ({fc:.2f}) + {ew:.2f} ({ec:.2f}) + "
                  f"{r['solve'] - fw - ew:.2f}; solve CPU {r['solve_cpu']:.2f}, system {r['sys']:.2f}, peak "
                  f"{r['peak_gib']:.2f} | {checks}", flush=True)
        ratios[0].append(runs[pair[1]]["solve"] / runs[pair[0]]["solve"])
        ratios[1].append(runs[pair[1]]["solve_cpu"] / runs[pair[0]]["solve_cpu"])
    for name, rs in zip(("wall", "CPU"), ratios):
        print(f"solve auto / double, {name}: median {sorted(rs)[len(rs) // 2]:.2f} ({', '.join(f'{x:.2f}' for x in rs)})")


if __name__ == "__main__":
    if "--mixed" in sys.argv:
        mixed(int(sys.argv[sys.argv.index("--mixed") + 1]))
    elif "--lu" in sys.argv:
        lu_old_new(int(sys.argv[sys.argv.index("--lu") + 1]))
    elif "--target" in sys.argv:
        target(int(sys.argv[sys.argv.index("--target") + 1]))
    else:
        main("--quick" in sys.argv)
