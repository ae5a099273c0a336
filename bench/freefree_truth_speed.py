"""Full-model free-free solve of the assembled spacecraft (fem.assembled) per gimbal angle,
and the receiver's cantilever modes scaled from the transmitter's instead of solved.

1. Per α (the run's truth angles), default solid mesh (two 13 440-DOF hex20 bodies joined at
   B*, 25 350 DOF), 40 elastic + 6 rigid roots, on each installed factorization path
   (SuperLU always, PARDISO / CHOLMOD where installed), the same run:
   old — a new factorization of the whole K − σM at every angle (fem.assembled.free_free_modes
   without ``interiors``); lanczos — each body's interior factored once and every angle solved
   by Lanczos through the 6 DOF at B* (``interiors``); ritz — the truth study's: each body's
   interior factored and its Ritz basis built once (40 cantilever modes and Krylov blocks), every
   angle by Rayleigh–Ritz on them, certified (fem.assembled.free_free_ritz_modes). Printed: the
   wall and process-CPU times per angle (CPU not shown at the angle that builds the once-per-body
   part, its time shown apart), the largest relative difference of the elastic roots from old,
   and the ritz roots' certified bound.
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
from fem.assembled import N_RIGID, InteriorFactors, assemble_bodies, free_free_modes, free_free_ritz_modes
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
    """Print one line per truth angle: the whole K − σM factored (old), the Lanczos through B* on
    the interior factors (lanczos), and Rayleigh–Ritz on the interior bases (ritz, the truth
    study's), each with its own InteriorFactors; the once-per-body work is printed apart."""
    modes = [cantilever_modes(models[b], n_modes=N_ELASTIC) for b in ("transmitter", "receiver")]
    lanczos, ritz = InteriorFactors(), InteriorFactors()
    print(f"{method}: {'alpha':>6} {'n_dof':>6} {'old s':>7} {'lanczos s':>9} {'ritz s':>7} {'old cpu':>7} "
          f"{'lanczos cpu':>11} {'ritz cpu':>8} {'max |Δλ|/λ lanczos, ritz':>26} {'ritz bound':>10}")
    for a_deg in RunConfig().truth_angles_deg:
        am = assemble_bodies(placements(layout, models, np.radians(a_deg)), interiors=ritz)
        old, t_old, c_old = timed_cpu(lambda: free_free_modes(am, N_ELASTIC, factor_method=method))
        row = []
        for cache, solve in ((lanczos, lambda: free_free_modes(am, N_ELASTIC, factor_method=method, interiors=lanczos)),
                             (ritz, lambda: free_free_ritz_modes(am, N_ELASTIC, ritz, modes, factor_method=method))):
            before = cache.factor_s + cache.basis_s
            got, t, c = timed_cpu(solve)
            if cache.factor_s + cache.basis_s > before:  # the once-per-body work, printed below
                t, c = t - (cache.factor_s + cache.basis_s - before), float("nan")
            k = min(old.eigenvalues.size, got.eigenvalues.size)
            row.append((got, t, c, np.max(np.abs(got.eigenvalues[N_RIGID:k] / old.eigenvalues[N_RIGID:k] - 1))))
        (_, t_l, c_l, d_l), (new, t_r, c_r, d_r) = row
        print(f"{'':{len(method) + 1}} {a_deg:6g} {am.n_dof:6d} {t_old:7.2f} {t_l:9.2f} {t_r:7.2f} {c_old:7.2f} "
              f"{c_l:11.2f} {c_r:8.2f} {d_l:13.1e} {d_r:12.1e} {new.elastic_bound_rel:10.1e}")
    print(f"{'':{len(method) + 1}} once: lanczos {lanczos.n_factorizations} interior factorizations "
          f"{lanczos.factor_s:.2f} s; ritz the same {ritz.factor_s:.2f} s + bases {ritz.basis_s:.2f} s "
          f"({new.factor_method})")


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
