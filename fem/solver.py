"""Sparse generalized eigen-solver for the fixed-interface (cantilever) modes.

K_II φ = λ M_II φ, lowest ``n`` modes by shift-invert Lanczos (σ = 0: K_II is
positive definite once A is clamped). The factorization of K_II decides the cost
(shared/PERF-NOTES.md, re-measured in bench/solver_speed.py):

- CHOLMOD (scikit-sparse), when importable: supernodal Cholesky P K Pᵀ = L Lᵀ with CHOLMOD's
  default fill-reducing ordering (best of AMD and METIS; METIS alone and NESDIS were slower
  here). Lanczos then runs in standard mode on the symmetric C = L⁻¹ P M Pᵀ L⁻ᵀ
  (eigenvalues 1/λ, φ = Pᵀ L⁻ᵀ z), blocked (below): one M product per vector instead of the
  three of the generalized shift-invert mode;
- otherwise SuperLU with the symmetric ``MMD_AT_PLUS_A`` ordering, no partial pivoting
  (``diag_pivot_thresh=0``, valid for SPD matrices) in symmetric mode: ~5× faster and ~half the
  memory of scipy's default COLAMD ordering on the hex20 tube; Lanczos in shift-invert mode.

On C the Lanczos recurrence is blocked (block size ``BLOCK_SIZE``, full reorthogonalization,
thick restart: block Lanczos as in Golub & Van Loan, Matrix Computations, 4th ed., ch. 10, with
Stewart's Krylov–Schur restart, SIAM J. Matrix Anal. Appl. 23 (2002) 601): CHOLMOD's
triangular solves cost ~3× less per vector with 6–8 right-hand sides than with one, and a block
of b ≥ 2 random vectors holds both copies of each exactly degenerate pair of the axisymmetric
tube directly, where single-vector ARPACK sees the second copy only through round-off.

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

# ARPACK tolerance (SuperLU path) on the Ritz residual relative to the Ritz value: machine
# precision. A looser 1e-10 halves the solves on the hex20 tube but let ARPACK skip the partner
# of a degenerate pair (single-vector Lanczos sees the second copy only through round-off).
LANCZOS_TOL = 0.0
# Block Lanczos on C (CHOLMOD path): block size, and the Ritz residual ‖C z − μ z‖ allowed
# relative to μ. 1e-12 gives ‖Kφ − λMφ‖/‖Kφ‖ at the round-off floor of the tol = 0 ARPACK solve
# (1.1e-11 on the hex20 tube) and frequencies equal to it within 1e-14.
BLOCK_SIZE = 6
BLOCK_TOL = 1e-12
# Block applications after which block Lanczos gives up (the 90k-DOF tube needs 18) and the
# solve falls back to ARPACK on C: a stagnating residual must not hang the run.
BLOCK_MAX_STEPS = 200


class _NotConverged(RuntimeError):
    """Block Lanczos reached BLOCK_MAX_STEPS without meeting BLOCK_TOL."""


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


def _block_lanczos(apply: Callable[[np.ndarray], np.ndarray], n: int, n_wanted: int,
                   block: int = BLOCK_SIZE, tol: float = BLOCK_TOL, max_dim: int | None = None,
                   max_steps: int | None = None):
    """(μ descending, z) the ``n_wanted`` largest eigenpairs of the symmetric n × n operator
    ``apply`` (an (n, b) block → its image), by block Lanczos from a seeded random block.

    The basis V is kept orthonormal (classical Gram–Schmidt against the recurrence's blocks,
    then once more against all of V), so C V = V H + Q R Eᵀ holds with H = Vᵀ C V formed
    explicitly, Q the next block and E the last block of columns: the residual of a Ritz pair
    (θ, V y) is ‖R y_last‖ without a solve. When V would exceed ``max_dim`` columns (default
    2 n_wanted + 16 block) it is restarted on its n_wanted + 2 block leading Ritz vectors (thick
    restart), and Q carries on. For n ≤ max_dim, C is formed column by column and solved
    densely. Raises _NotConverged after ``max_steps`` (default BLOCK_MAX_STEPS) block
    applications."""
    max_dim = max_dim or 2 * n_wanted + 16 * block
    max_steps = max_steps or BLOCK_MAX_STEPS
    if n <= max_dim:
        mu, z = np.linalg.eigh(apply(np.eye(n)))
        return mu[::-1][:n_wanted], z[:, ::-1][:, :n_wanted]
    keep = n_wanted + 2 * block
    v = np.empty((n, max_dim), order="F")
    v[:, :block] = _orthonormal(np.random.default_rng(0).standard_normal((n, block)))[0]
    h = np.zeros((max_dim, max_dim))
    # V[:, :m] have their images in H; C V[:, m:m+b] lies in span V[:, lo:] in exact arithmetic.
    m = lo = 0
    for _ in range(max_steps):
        w = apply(v[:, m:m + block])
        # The recurrence against V[:, lo:] (the last two blocks, or all columns after a restart),
        # then one pass against the whole basis: together the coefficients of w on V.
        g = v[:, lo:m + block].T @ w
        r = w - v[:, lo:m + block] @ g
        c = v[:, :m + block].T @ r
        r -= v[:, :m + block] @ c
        c[lo:] += g
        h[:m, m:m + block], h[m:m + block, :m] = c[:m], c[:m].T
        h[m:m + block, m:m + block] = (c[m:] + c[m:].T) / 2
        lo, m = m, m + block
        q, r = _orthonormal(r)
        theta, y = np.linalg.eigh(h[:m, :m])
        theta, y = theta[::-1], y[:, ::-1]
        if np.all(np.linalg.norm(r @ y[m - block:m, :n_wanted], axis=0) <= tol * theta[:n_wanted]):
            return theta[:n_wanted], v[:, :m] @ y[:, :n_wanted]
        if m + block > max_dim:
            v[:, :keep] = v[:, :m] @ y[:, :keep]
            h[:] = 0.0
            h[:keep, :keep] = np.diag(theta[:keep])
            lo, m = 0, keep
        v[:, m:m + block] = q
    raise _NotConverged(f"block Lanczos: {max_steps} block steps without reaching tol {tol}")


def _orthonormal(a: np.ndarray):
    """Thin Householder QR (scipy's economic mode: 2–3× faster than numpy's for n × 8)."""
    return sla.qr(a, mode="economic", check_finite=False)


def _lanczos(k: sp.spmatrix, m: sp.spmatrix, n_modes: int, factor: Factor):
    """(λ, φ) unsorted, from a seeded start (ARPACK's own is random per process, and
    byte-identical modal files across runs need identical round-off): ARPACK shift-invert on an
    LU factor, block Lanczos on C for a Cholesky factor."""
    n = k.shape[0]
    if factor.solve_l is None:
        op = spla.LinearOperator((n, n), matvec=factor.solve, dtype=float)
        v0 = np.random.default_rng(0).standard_normal(n)
        return spla.eigsh(k, k=n_modes, M=m, sigma=0.0, which="LM", OPinv=op, v0=v0, tol=LANCZOS_TOL)
    p = factor.perm

    def unpermute(y):  # Pᵀ y
        x = np.empty_like(y)
        x[p] = y
        return x

    def c_block(z):  # C z = L⁻¹ P M Pᵀ L⁻ᵀ z, z of shape (n, b)
        return factor.solve_l((m @ unpermute(factor.solve_lt(z)))[p])

    try:
        mu, z = _block_lanczos(c_block, n, n_modes)
    except _NotConverged:
        c = spla.LinearOperator((n, n), matvec=c_block, dtype=float)
        mu, z = spla.eigsh(c, k=n_modes, which="LA", v0=np.random.default_rng(0).standard_normal(n), tol=LANCZOS_TOL)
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
