"""Throughput of the batched Eq 25 solver (brm_dyn.freefree.eigen.free_free_eigen), angles/second.

Two problems, each over the 181-angle grid α ∈ [0, π]:
1. the thesis case, 13 × 13 (5 + 5 modes, 3 rotations at B*; M indefinite → condensed path),
   target ≥ 1e4 angles/s; baseline: per-angle scipy.linalg.eig(K, M) (general QZ, the only
   scipy driver that accepts an indefinite M);
2. 20 modes per body with 6 rigid DOF, 46 × 46, physical coupling (M positive definite →
   Cholesky path), target ≥ 2e3 angles/s; baseline: per-angle scipy.linalg.eigh(K, M).
The 46 × 46 case is also timed eigenvalues-only (modes=False; baseline eigh eigvals_only).
Each problem is also timed for the whole pipeline (Eq 15–18 transform + Eq 24 assembly + solve).
The 46 × 46 coupling is synthetic but physical: per body M_AE = √0.5 · Q Lᵀ with Q orthonormal
columns and M_AR = L Lᵀ the Figure 11 hollow cylinder about its base, so Σ M_AEᵀM_AE = M_AR / 2.

Run: python bench/freefree_speed.py   (about 10 s; timings vary ~1.5× between runs)
"""

import time

import numpy as np
import scipy.linalg
from threadpoolctl import threadpool_limits

from brm_dyn.freefree.fe_case import N_RIGID
from brm_dyn.freefree.eigen import assemble_free_free, default_alpha_grid, free_free_eigen
from brm_dyn.spacecraft.layout import BODIES, load_layout
from brm_dyn.freefree.thesis_case import N_RIGID_ROTATION_ONLY, figure11_rigid_bodies, thesis_matrices
from brm_dyn.spacecraft.transforms import transform_to_body

ALPHA = default_alpha_grid()


def rate(fn, n_angles: int, min_time: float = 1.0) -> float:
    """Angles per second of fn() (best of repeated runs within min_time)."""
    best, spent = np.inf, 0.0
    while spent < min_time:
        t0 = time.perf_counter()
        fn()
        dt = time.perf_counter() - t0
        best, spent = min(best, dt), spent + dt
    return n_angles / best


def problem_46(n_modes: int = 20):
    rng = np.random.default_rng(0)
    rigid = figure11_rigid_bodies()
    M_AR = {b: rigid[b].rigid_mass_about_reference() for b in BODIES}
    M_AE = {}
    for b in BODIES:
        q, _ = np.linalg.qr(rng.normal(size=(n_modes, 6)))
        M_AE[b] = np.sqrt(0.5) * q @ np.linalg.cholesky(M_AR[b]).T
    omega = {b: np.sort(rng.uniform(5.0, 200.0, n_modes)) for b in BODIES}
    layout = load_layout()

    def build():
        s = transform_to_body(layout, M_AR, M_AE, ALPHA)
        return assemble_free_free(omega["transmitter"], omega["receiver"], s.transmitter.M_AEO,
                                  s.receiver.M_AEO, s.M_ARO)
    return build


def main():
    rows = []
    with threadpool_limits(1):  # 2 shared cores: single-threaded LAPACK for both sides
        M13, K13 = thesis_matrices(ALPHA)
        base13 = rate(lambda: [scipy.linalg.eig(K13[i], M13[i], right=False) for i in range(ALPHA.size)], ALPHA.size)
        ours13 = rate(lambda: free_free_eigen(M13, K13, N_RIGID_ROTATION_ONLY, ALPHA), ALPHA.size)
        pipe13 = rate(lambda: free_free_eigen(*thesis_matrices(ALPHA), N_RIGID_ROTATION_ONLY, ALPHA), ALPHA.size)
        rows.append(("thesis 13x13 (indefinite M)", 1e4, base13, ours13, pipe13))

        build = problem_46()
        M46, K46 = build()
        base46 = rate(lambda: [scipy.linalg.eigh(K46[i], M46[i]) for i in range(ALPHA.size)], ALPHA.size)
        ours46 = rate(lambda: free_free_eigen(M46, K46, N_RIGID, ALPHA), ALPHA.size)
        pipe46 = rate(lambda: free_free_eigen(*build(), N_RIGID, ALPHA), ALPHA.size)
        rows.append(("20+20 modes, 6 rigid, 46x46 (SPD)", 2e3, base46, ours46, pipe46))
        base46v = rate(lambda: [scipy.linalg.eigh(K46[i], M46[i], eigvals_only=True) for i in range(ALPHA.size)], ALPHA.size)
        ours46v = rate(lambda: free_free_eigen(M46, K46, N_RIGID, ALPHA, modes=False), ALPHA.size)
        pipe46v = rate(lambda: free_free_eigen(*build(), N_RIGID, ALPHA, modes=False), ALPHA.size)
        rows.append(("46x46, eigenvalues only", 2e3, base46v, ours46v, pipe46v))
        res = free_free_eigen(M46, K46, N_RIGID, ALPHA)
        assert res.m_positive_definite.all() and res.rigid_ok.all() and res.max_residual.max() < 1e-10

    print(f"{'problem':<36}{'target/s':>10}{'baseline/s':>12}{'batched/s':>11}{'ratio':>7}"
          f"{'pipeline/s':>12}{'ratio':>7}  meets target")
    for name, target, base, ours, pipe in rows:
        print(f"{name:<36}{target:>10.0f}{base:>12.0f}{ours:>11.0f}{ours / base:>7.1f}"
              f"{pipe:>12.0f}{pipe / base:>7.1f}  {'yes' if ours >= target else 'NO'}")
    print("baseline: one scipy.linalg call per angle (eig for the indefinite 13x13, eigh for 46x46);"
          " batched: free_free_eigen on the stacked (181, N, N) arrays, including residual checks;"
          " pipeline: + Eq 15-18 transforms and Eq 24 assembly.")


if __name__ == "__main__":
    main()
