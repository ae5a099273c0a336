"""Full-model free-free solve of the assembled spacecraft (fem.assembled) per gimbal angle,
and the receiver's cantilever modes scaled from the transmitter's instead of solved.

1. Per α (0, 45, 90, 180°), default solid mesh (two 13 440-DOF hex20 bodies joined at B*,
   25 350 DOF), 40 elastic + 6 rigid roots: assembly, then the solve on the fast path
   (fem.solver: PARDISO or CHOLMOD, block Lanczos on K − σM), target ≤ 3 s per angle;
   baseline: scipy's ARPACK in shift-invert mode on (K, M) at the same σ with SuperLU (what
   one would write without fem.solver). Printed as times and their ratio.
2. Cantilever modes of one body for n = 10, 20, 40 (the cost of the default n_modes = 20 and of
   its 2n reference), and of both bodies (2 × 20 modes): two direct solves against one solve and
   a density scaling (fem.scaling); the largest frequency difference between the two ways.

Run: python bench/freefree_truth_speed.py   (about a minute; timings vary ~1.5× between runs)
"""

import time

import numpy as np
import scipy.sparse.linalg as spla

from brm_dyn.spacecraft.layout import load_layout
from brm.report.config import RunConfig
from brm.studies.truth import placements
from fem.assembled import N_RIGID, assemble_bodies, free_free_modes
from fem.body import receiver, transmitter
from fem.model import build_model
from fem.modes import cantilever_modes
from fem.scaling import density_scaled

N_ELASTIC = 40


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main():
    models = {"transmitter": build_model(transmitter(), "solid"), "receiver": build_model(receiver(), "solid")}
    layout = load_layout()
    print(f"{'alpha':>6} {'n_dof':>6} {'assemble s':>10} {'fast s':>7} {'method':>8} {'ARPACK+SuperLU s':>16} "
          f"{'ratio':>6} {'max |Δf|/f':>10}")
    for a_deg in RunConfig().truth_angles_deg:
        am, t_asm = timed(lambda: assemble_bodies(placements(layout, models, np.radians(a_deg))))
        fast, t_fast = timed(lambda: free_free_modes(am, N_ELASTIC))
        sigma = fast.shift

        def baseline():
            lu = spla.splu((am.K - sigma * am.M).tocsc())
            op = spla.LinearOperator(am.K.shape, matvec=lu.solve, dtype=float)
            return spla.eigsh(am.K, k=N_ELASTIC + N_RIGID, M=am.M, sigma=sigma, which="LM", OPinv=op,
                              v0=np.random.default_rng(0).standard_normal(am.n_dof))[0]

        lam, t_base = timed(baseline)
        f_base = np.sqrt(np.abs(np.sort(lam)[N_RIGID:])) / (2 * np.pi)
        diff = np.max(np.abs(f_base / fast.elastic_frequencies_hz[:N_ELASTIC] - 1))
        print(f"{a_deg:6g} {am.n_dof:6d} {t_asm:10.2f} {t_fast:7.2f} {fast.factor_method:>8} {t_base:16.2f} "
              f"{t_base / t_fast:6.1f} {diff:10.1e}")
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
