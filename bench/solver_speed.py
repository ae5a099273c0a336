"""Assembly and cantilever-solve time against DOF count, per element family and factorization,
with CalculiX (``ccx``, C3D20) on the same hex20 mesh as the baseline run in this same script.

Each configuration runs in a fresh subprocess so its peak memory (ru_maxrss) is its own.
Target (issue 2): the ~90 000-DOF hex20 solid, 10 modes, assembled and solved in ≤ 10 s and
≤ 4 GiB on this 2-core machine (where CalculiX takes ~40 s: ≈ 0.25× CalculiX). Prints a table
of times and ratios; asserts nothing.

Usage: python bench/solver_speed.py [--quick | --target N | --lu N | --mixed N]
  --quick     the two smaller meshes of each family
  --target N  only the target mesh: N rounds of CalculiX and each fast method (in an order that
              rotates from round to round), interleaved
              so that every ratio compares runs minutes apart (this machine's speed drifts up
              to 2× over an hour); prints each round and the median ratio
  --lu N      the plain install's path, old (SuperLU minimum degree, ARPACK shift-invert: the
              fallback, forced by BLOCK_MAX_STEPS = 0) against SuperLU minimum degree with block
              Lanczos in the M inner product, and against the new path (nested dissection,
              block Lanczos), N interleaved rounds on the default and fine solids and the
              90 240-DOF target (20, 20 and 10 modes): wall and process-CPU times of the
              factorization + solve, ratios old / each, the largest frequency difference
  --mixed N   PARDISO in double precision (fem.solver's path) against mixed precision on the
              target's K_II, N interleaved rounds in fresh processes: a single-precision factor
              (fem.pardiso, single=True), block Lanczos on its operator to MIXED_LANCZOS_TOL,
              then Rayleigh–Ritz in double with the true K_II and M_II on the Lanczos basis,
              enlarged by the single-precision solves of the Ritz residuals (Davidson) until every
              Ritz pair passes the double path's stop test (the residual on C to BLOCK_TOL), and
              Φ_R by iterative refinement to the double solve's residual; per phase wall / CPU /
              system time, peak memory, the checks and the frequencies' largest difference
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
METHODS = tuple(m for m in available_methods() if m != "superlu-colamd")

CHILD = r"""
import json, resource, sys, time
import fem.modes
import fem.solver
from fem.body import transmitter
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
print(json.dumps({"n_dof": model.n_dof, "assemble": t1 - t0, "solve": t2 - t1, "cpu": c2 - c0, "solve_cpu": c2 - c1,
                  "phases": phases, "f1": res.frequencies_hz[0], "f": res.frequencies_hz.tolist(),
                  "peak_gib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20}))
"""


MIXED_LANCZOS_TOL = 1e-5  # the single-precision operator's own accuracy is ~1e-4 (fem.pardiso)
MIXED_CHILD = r"""
import json, resource, sys, time
import numpy as np
import scipy.linalg as sla
from threadpoolctl import threadpool_limits
from fem import pardiso
from fem.attachment import BaseRegion, partition
from fem.body import transmitter
from fem.model import build_model
from fem.solver import BLOCK_TOL, _block_lanczos, factorize, lowest_modes
from modal_data.mac import PAIR_RTOL
variant, counts, n_modes, lanczos_tol = sys.argv[1], json.loads(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
group = (1.0 + PAIR_RTOL) ** 2 - 1.0
phases, stats = {}, {}


def clock():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return np.array([time.perf_counter(), r.ru_utime + r.ru_stime, r.ru_stime])


def phase(name, start):
    now = clock()
    phases[name] = (now - start).tolist()
    return now


t = clock()
model = build_model(transmitter(), "solid", **counts)
part = partition(model, BaseRegion())
k, m, k_ia = part.K_II, part.M_II, np.asarray(part.K_IA)
t = phase("assemble", t)
if variant == "double":
    f = factorize(k, "pardiso", model.dofs_per_node)
    t = phase("factorize", t)
    lam, phi = lowest_modes(k, m, n_modes, factor=f, group_rtol=group)
    t = phase("eigen", t)
    phi_r = -f.solve(k_ia)
    t = phase("phi_R", t)
else:
    f = pardiso.PardisoCholesky(k, block=model.dofs_per_node, single=True)
    t = phase("factorize", t)

    def solve(r):  # the single-precision solve of double-precision columns, scaled into float32's range
        s = np.abs(r).max(axis=0)
        s[s == 0.0] = 1.0
        return f.solve(r / s) * s

    with threadpool_limits(limits=1, user_api="blas"):
        basis = []  # the backward images of the Lanczos blocks and their M products

        def apply(z):
            x = f.backward(z)
            mx = m @ x
            basis.append((x, mx))
            return f.forward(mx), x

        mu, _ = _block_lanczos(apply, k.shape[0], n_modes, tol=lanczos_tol, group_rtol=group, images=True)
        count = mu.size
        s_, ms = np.hstack([b[0] for b in basis]), np.hstack([b[1] for b in basis])
        ks = k @ s_
        stats.update(lanczos_steps=len(basis), refine_steps=0, refine_columns=0)
        while True:  # Rayleigh–Ritz in double (the K-Gram matrix: the basis is ~K-orthonormal), Davidson
            a, b = s_.T @ ms, s_.T @ ks
            theta, y = sla.eigh((a + a.T) / 2, (b + b.T) / 2)
            y = y[:, ::-1][:, :count]
            lam = 1.0 / theta[::-1][:count]
            phi, kphi, mphi = s_ @ y, ks @ y, ms @ y
            norm = 1.0 / np.sqrt(np.einsum("ij,ij->j", phi, mphi))
            phi, kphi, mphi = phi * norm, kphi * norm, mphi * norm
            r = kphi - mphi * lam
            w = solve(r)
            stats["refine_columns"] += w.shape[1]
            # the double path's stop test: ‖C z − μ z‖ / μ = ‖K φ − λ M φ‖_K⁻¹ / √λ (φᵀ M φ = 1)
            c_res = np.sqrt(np.abs(np.einsum("ij,ij->j", r, w)) / lam)
            open_ = c_res > BLOCK_TOL
            if not open_.any():
                break
            w = w[:, open_]
            for _ in range(2):
                w -= s_ @ sla.solve((b + b.T) / 2, ks.T @ w, assume_a="pos")
            kw = k @ w
            c = sla.cholesky(w.T @ kw)
            w, kw = sla.solve_triangular(c, w.T, trans="T").T, sla.solve_triangular(c, kw.T, trans="T").T
            s_, ks, ms = np.hstack([s_, w]), np.hstack([ks, kw]), np.hstack([ms, m @ w])
            stats["refine_steps"] += 1
        stats["c_residual_max"] = float(c_res.max())
    t = phase("eigen", t)
    x = solve(k_ia)
    for step in range(1, 20):  # iterative refinement of Φ_R to the double solve's residual
        r = k_ia - k @ x
        if np.all(np.linalg.norm(r, axis=0) <= 1e-13 * np.linalg.norm(k_ia, axis=0)):
            break
        x += solve(r)
    stats["phi_R_refinements"] = step
    phi_r = -x
    t = phase("phi_R", t)
kphi, mphi = k @ phi, m @ phi
stats.update(
    eigen_residual_max=float((np.linalg.norm(kphi - mphi * lam, axis=0) / np.linalg.norm(kphi, axis=0)).max()),
    orthonormality_max=float(np.abs(phi.T @ mphi - np.eye(lam.size)).max()),
    phi_R_residual_max=float((np.linalg.norm(k @ phi_r + k_ia, axis=0) / np.linalg.norm(k_ia, axis=0)).max()))
print(json.dumps({"phases": phases, "stats": stats, "f": (np.sqrt(np.sort(lam)) / (2 * np.pi)).tolist(),
                  "peak_gib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20}))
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
          f"{'total s':>8s} {'peak GiB':>8s}  f1 Hz")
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
                      f"{r['solve']:8.2f} {total:8.2f} {r['peak_gib']:8.2f}  {r['f1']:.5f}", flush=True)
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
    fast = [m for m in METHODS if not m.startswith("superlu")]
    ratios = {m: [] for m in fast}
    cpu_ratios = {m: [] for m in fast}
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
            line += (f" | {m} {r['assemble']:.2f} + {r['solve']:.2f} = {total:.2f} s ({r['cpu']:.1f} s CPU) "
                     f"{r['peak_gib']:.2f} GiB {total / wall:.2f}x ({r['cpu'] / cpu:.2f}x); {split}")
        print(line, flush=True)
    for m, rs in ratios.items():
        if rs:
            print(f"{m}: median ratio {sorted(rs)[len(rs) // 2]:.2f}x CalculiX wall, "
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


def mixed(rounds: int, n_modes: int = 10) -> None:
    """Double against mixed precision on the target (MIXED_CHILD), rounds interleaved in fresh
    processes, the order alternating: the first large process after a pause pays its memory's
    first touches (docs/MEASUREMENTS.md)."""
    print(f"PARDISO on the target {TARGET}, {n_modes} modes: double (fem.solver) against mixed precision "
          f"(single-precision factor and Lanczos to {MIXED_LANCZOS_TOL:g}, then Rayleigh–Ritz and Davidson in "
          f"double to the double path's stop test); phases wall / CPU / system s")
    solve_times = {"double": [], "mixed": []}
    for k in range(rounds):
        order = ["double", "mixed"] if k % 2 == 0 else ["mixed", "double"]
        runs = {}
        for variant in order:
            out = subprocess.run([sys.executable, "-c", MIXED_CHILD, variant, json.dumps(TARGET), str(n_modes),
                                  str(MIXED_LANCZOS_TOL)], capture_output=True, text=True, check=False)
            if out.returncode != 0:
                print(f"round {k + 1}: {variant} failed: {out.stderr.strip().splitlines()[-1]}")
                return
            runs[variant] = json.loads(out.stdout.strip().splitlines()[-1])
        df = max(abs(a / b - 1) for a, b in zip(runs["mixed"]["f"], runs["double"]["f"]))
        print(f"round {k + 1} (load {os.getloadavg()[0]:.1f}, order {', '.join(order)}), "
              f"mixed − double frequencies: max |Δf|/f {df:.1e}")
        for variant in ("double", "mixed"):
            r = runs[variant]
            ph = r["phases"]
            solve = [sum(ph[p][i] for p in ("factorize", "eigen", "phi_R")) for i in range(3)]
            solve_times[variant].append(solve)
            cells = " | ".join(f"{p} {w:.2f} / {c:.2f} / {s:.2f}" for p, (w, c, s) in ph.items())
            print(f"  {variant:6s} {cells} | solve {solve[0]:.2f} / {solve[1]:.2f} / {solve[2]:.2f}, "
                  f"peak {r['peak_gib']:.2f} GiB; {json.dumps({a: float(f'{b:.3g}') for a, b in r['stats'].items()})}",
                  flush=True)
    for i, name in ((0, "wall"), (1, "CPU")):
        ratios = sorted(mx[i] / db[i] for mx, db in zip(solve_times["mixed"], solve_times["double"]))
        print(f"mixed / double, factorize + eigen + Φ_R {name}: median {ratios[len(ratios) // 2]:.2f} "
              f"(rounds {', '.join(f'{x:.2f}' for x in ratios)})")


if __name__ == "__main__":
    if "--mixed" in sys.argv:
        mixed(int(sys.argv[sys.argv.index("--mixed") + 1]))
    elif "--lu" in sys.argv:
        lu_old_new(int(sys.argv[sys.argv.index("--lu") + 1]))
    elif "--target" in sys.argv:
        target(int(sys.argv[sys.argv.index("--target") + 1]))
    else:
        main("--quick" in sys.argv)
