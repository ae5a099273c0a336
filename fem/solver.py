"""Sparse generalized eigen-solver for the fixed-interface (cantilever) modes.

K_II φ = λ M_II φ, lowest ``n`` modes by shift-invert Lanczos (ARPACK ``eigsh``, σ = 0: K_II is
positive definite once A is clamped). The factorization of K_II decides the cost
(shared/PERF-NOTES.md, re-measured in bench/solver_speed.py):

- CHOLMOD (scikit-sparse), when importable: supernodal Cholesky P K Pᵀ = L Lᵀ with CHOLMOD's
  default fill-reducing ordering (best of AMD and METIS; METIS alone and NESDIS were slower
  here). Lanczos then runs in ARPACK's standard mode on the symmetric C = L⁻¹ P M Pᵀ L⁻ᵀ
  (eigenvalues 1/λ, φ = Pᵀ L⁻ᵀ z): one M product per step instead of the three of the
  generalized shift-invert mode;
- otherwise SuperLU with the symmetric ``MMD_AT_PLUS_A`` ordering, no partial pivoting
  (``diag_pivot_thresh=0``, valid for SPD matrices) in symmetric mode: ~5× faster and ~half the
  memory of scipy's default COLAMD ordering on the hex20 tube; Lanczos in shift-invert mode.

The same factor is reused for Φ_R = −K_II⁻¹ K_IA (Eq 12). In the Lanczos phase every BLAS
pool except the one under CHOLMOD is capped at one thread: two pools on two cores oversubscribe
and halve its speed, while CHOLMOD's triangular solves gain from both cores (6.4 s against 8.4 s
with every pool at one thread, on the 90 240-DOF hex20).
"""

import os
from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_info, threadpool_limits

from fem.errors import FEInputError

# ARPACK tolerance on the Ritz residual relative to the Ritz value: machine precision. A looser
# 1e-10 halves the solves on the hex20 tube but let ARPACK skip the partner of a degenerate pair
# (single-vector Lanczos sees the second copy of a symmetric pair only through round-off).
LANCZOS_TOL = 0.0


def _openblas_coretype() -> str | None:
    """An OpenBLAS kernel family for this x86-64 CPU, from its instruction-set flags.

    Debian's OpenBLAS 0.3.21 (the BLAS under Debian's CHOLMOD) does not recognize some recent
    Xeons and falls back to its "Prescott" (SSE3) kernels, which made the factorization 2–3×
    slower here; numpy's own OpenBLAS is unaffected. None where the flags are unknown."""
    try:
        with open("/proc/cpuinfo") as f:
            flags = next((line.split(":", 1)[1].split() for line in f if line.startswith("flags")), [])
    except OSError:
        return None
    if {"avx512f", "avx512bw", "avx512vl", "avx512dq", "avx512cd"} <= set(flags):
        return "SkylakeX"
    if {"avx2", "fma"} <= set(flags):
        return "Haswell"
    return None


def _import_cholmod():
    """(scikit-sparse's ``cholesky`` or None, the file paths of the BLAS libraries that came in
    with it). OpenBLAS reads OPENBLAS_CORETYPE only while it loads, so the variable is set
    (unless the user set it) just around the import."""
    coretype = None if "OPENBLAS_CORETYPE" in os.environ else _openblas_coretype()
    if coretype:
        os.environ["OPENBLAS_CORETYPE"] = coretype
    before = {lib["filepath"] for lib in threadpool_info()}
    try:
        from sksparse.cholmod import cholesky
    except ImportError:  # pragma: no cover - depends on the machine
        cholesky = None
    finally:
        if coretype:
            del os.environ["OPENBLAS_CORETYPE"]
    blas = frozenset(lib["filepath"] for lib in threadpool_info() if lib["user_api"] == "blas"
                     and lib["filepath"] not in before) if cholesky else frozenset()
    return cholesky, blas


def _lanczos_thread_limits(method: str):
    """Thread caps for the Lanczos phase: one thread for every BLAS pool but CHOLMOD's own
    (all of them where CHOLMOD is not used or shares a pool name with another library)."""
    blas = [lib for lib in threadpool_info() if lib["user_api"] == "blas"]
    mine = {lib["prefix"] for lib in blas if lib["filepath"] in _CHOLMOD_BLAS}
    others = {lib["prefix"] for lib in blas if lib["filepath"] not in _CHOLMOD_BLAS}
    if method != "cholmod" or not mine or mine & others:
        return threadpool_limits(limits=1, user_api="blas")
    return threadpool_limits(limits={prefix: 1 for prefix in others})


_cholmod, _CHOLMOD_BLAS = _import_cholmod()


@dataclass(frozen=True)
class Factor:
    """A factorization of an SPD matrix A: ``solve(b)`` for b of shape (n,) or (n, k).

    A Cholesky factor also carries ``perm`` and the triangular solves ``solve_l`` (L⁻¹ b),
    ``solve_lt`` (L⁻ᵀ b) of A[perm][:, perm] = L Lᵀ; they are None for an LU factor."""

    method: str
    solve: Callable[[np.ndarray], np.ndarray]
    perm: np.ndarray | None = None
    solve_l: Callable[[np.ndarray], np.ndarray] | None = None
    solve_lt: Callable[[np.ndarray], np.ndarray] | None = None


def factorize(a: sp.spmatrix, method: str = "auto") -> Factor:
    """Factorize SPD ``a``: ``auto`` picks CHOLMOD when available, else SuperLU with the
    symmetric minimum-degree ordering; ``superlu-colamd`` is scipy's default (the baseline)."""
    a = sp.csc_matrix(a)
    if method == "auto":
        method = "cholmod" if _cholmod is not None else "superlu-mmd"
    if method == "cholmod":
        f = _cholmod(a, mode="supernodal")
        return Factor(method, f, f.P(), lambda b: f.solve_L(b, use_LDLt_decomposition=False),
                      lambda b: f.solve_Lt(b, use_LDLt_decomposition=False))
    if method == "superlu-mmd":
        lu = spla.splu(a, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    elif method == "superlu-colamd":
        lu = spla.splu(a)
    else:
        raise FEInputError(f"factorization method = {method!r} is not allowed; allowed: auto, cholmod, "
                           "superlu-mmd, superlu-colamd")
    return Factor(method, lu.solve)


def _lanczos(k: sp.spmatrix, m: sp.spmatrix, n_modes: int, factor: Factor):
    """(λ, φ) unsorted from ARPACK with a seeded start vector: ARPACK's own is random per
    process, and byte-identical modal files across runs need identical round-off."""
    n = k.shape[0]
    v0 = np.random.default_rng(0).standard_normal(n)
    if factor.solve_l is None:
        op = spla.LinearOperator((n, n), matvec=factor.solve, dtype=float)
        return spla.eigsh(k, k=n_modes, M=m, sigma=0.0, which="LM", OPinv=op, v0=v0, tol=LANCZOS_TOL)
    p = factor.perm

    def unpermute(y):  # Pᵀ y
        x = np.empty_like(y)
        x[p] = y
        return x

    def c_matvec(z):  # C z = L⁻¹ P M Pᵀ L⁻ᵀ z
        return factor.solve_l((m @ unpermute(factor.solve_lt(z)))[p])

    c = spla.LinearOperator((n, n), matvec=c_matvec, dtype=float)
    mu, z = spla.eigsh(c, k=n_modes, which="LA", v0=v0, tol=LANCZOS_TOL)
    return 1.0 / mu, unpermute(factor.solve_lt(z))


def lowest_modes(k: sp.spmatrix, m: sp.spmatrix, n_modes: int, factor: Factor | None = None, dense: bool = False):
    """Lowest ``n_modes`` eigenpairs of K φ = λ M φ (λ ascending, φ M-orthonormal).

    ``dense=True`` uses LAPACK on the full matrices (small models; allows every mode)."""
    if dense:
        lam, phi = sla.eigh(k.toarray(), m.toarray(), subset_by_index=[0, n_modes - 1])
        return lam, phi
    factor = factor or factorize(k)
    with _lanczos_thread_limits(factor.method):
        lam, phi = _lanczos(k, m, n_modes, factor)
    order = np.argsort(lam)
    lam, phi = lam[order], phi[:, order]
    # ARPACK's vectors are orthonormal to its tolerance; renormalize exactly (Eq 12: Φᵀ M Φ = I).
    phi = phi / np.sqrt(np.einsum("ik,ik->k", phi, m @ phi))
    return lam, phi
