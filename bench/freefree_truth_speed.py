"""Full-model free-free solve of the assembled spacecraft (fem.assembled) per gimbal angle,
and the receiver's cantilever modes scaled from the transmitter's instead of solved.

1. Per α (the run's truth angles), default solid mesh (two 13 440-DOF hex20 bodies joined at
   B*, 25 350 DOF), 40 elastic + 6 rigid roots, on each installed factorization path
   (SuperLU-MMD always, PARDISO / CHOLMOD where installed), the same run:
   old — a new factorization of the whole K − σM at every angle (fem.assembled.free_free_modes
   without ``interiors``); new — each body's interior factored once (at the first angle, its
   time shown apart) and every angle solved through the 6 DOF at B* (``interiors``). Printed:
   the wall and process-CPU times per angle (CPU not shown at the angle that factors), old /
   new, and the largest relative difference of the elastic roots.
2. Cantilever modes of one body for n = 10, 20, 40 (the cost of the default n_modes = 20 and of
   its 2n reference), and of both bodies (2 × 20 modes): two direct solves against one solve and
   a density scaling (fem.scaling); the largest frequency difference between the two ways.

Run: nice python bench/freefree_truth_speed.py   (a few minutes on SuperLU; timings vary ~1.5×
between runs on a shared machine, compare the ratios)
"""

import time

import numpy as np

from brm_dyn.spacecraft.layout import load_layout
from brm.report.config import RunConfig
from brm.studies.truth import placements
from fem.assembled import N_RIGID, InteriorFactors, assemble_bodies, free_free_modes
from fem.body import receiver, transmitter
from fem.model import build_model
from fem.modes import cantilever_modes
from fem.scaling import density_scaled
from fem.solver import available_methods

N_ELASTIC = 40


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def timed_cpu(fn):
    """(result, wall s, process CPU s): the CPU time moves less with the shared machine's load."""
    c0 = time.process_time()
    out, wall = timed(fn)
    return out, wall, time.process_time() - c0


def angles_old_vs_new(models, layout, method):
    """Print one line per truth angle: the old (whole K − σM) and new (per-body interiors) solve."""
    interiors = InteriorFactors()
    print(f"{method}: {'alpha':>6} {'n_dof':>6} {'assemble s':>10} {'old s':>7} {'new s':>7} {'old/new':>7} "
          f"{'old cpu s':>9} {'new cpu s':>9} {'old/new':>7} {'max |Δf|/f':>10}")
    for a_deg in RunConfig().truth_angles_deg:
        am, t_asm = timed(lambda: assemble_bodies(placements(layout, models, np.radians(a_deg))))
        old, t_old, c_old = timed_cpu(lambda: free_free_modes(am, N_ELASTIC, factor_method=method))
        before, n_before = interiors.factor_s, interiors.n_factorizations
        new, t_new, c_new = timed_cpu(lambda: free_free_modes(am, N_ELASTIC, factor_method=method,
                                                              interiors=interiors))
        if interiors.n_factorizations > n_before:  # the once-per-body factorizations, printed below
            t_new -= interiors.factor_s - before
            c_new = float("nan")
        k = min(old.eigenvalues.size, new.eigenvalues.size)
        diff = np.max(np.abs(new.eigenvalues[N_RIGID:k] / old.eigenvalues[N_RIGID:k] - 1))
        print(f"{'':{len(method) + 1}} {a_deg:6g} {am.n_dof:6d} {t_asm:10.2f} {t_old:7.2f} {t_new:7.2f} "
              f"{t_old / t_new:7.2f} {c_old:9.2f} {c_new:9.2f} {c_old / c_new:7.2f} {diff:10.1e}")
    print(f"{'':{len(method) + 1}} once: {interiors.n_factorizations} interior factorizations, "
          f"{interiors.factor_s:.2f} s in all")


def main():
    models = {"transmitter": build_model(transmitter(), "solid"), "receiver": build_model(receiver(), "solid")}
    layout = load_layout()
    for method in [m for m in available_methods() if m != "superlu-colamd"]:
        angles_old_vs_new(models, layout, method)
    for n in (10, 20, 40):  # the cost of the default n_modes (20) and of its 2n reference
        _, t_n = timed(lambda: cantilever_modes(models["transmitter"], n_modes=n))
        print(f"cantilever modes of one body, n = {n}: {t_n:.2f} s")
    direct, t_direct = timed(lambda: [cantilever_modes(m, n_modes=20) for m in models.values()])
    shared, t_shared = timed(lambda: density_scaled(cantilever_modes(models["transmitter"], n_modes=20),
                                                    models["receiver"]))
    diff = np.max(np.abs(shared.omega2 / direct[1].omega2 - 1))
    print(f"cantilever modes of both bodies: two solves {t_direct:.2f} s, one solve + scaling {t_shared:.2f} s "
          f"(ratio {t_direct / t_shared:.2f}); receiver ω² scaled vs solved: max rel diff {diff:.1e}")


if __name__ == "__main__":
    main()
