"""Sparse generalized eigen-solver for the fixed-interface (cantilever) modes.

K_II φ = λ M_II φ, lowest ``n`` modes by shift-invert Lanczos (ARPACK ``eigsh``, σ = 0: K_II is
positive definite once A is clamped). The factorization of K_II decides the cost
(shared/PERF-NOTES.md, re-measured in bench/solver_speed.py):

- CHOLMOD (scikit-sparse), when importable: supernodal Cholesky with a fill-reducing ordering,
  the fastest path measured here;
- otherwise SuperLU with the symmetric ``MMD_AT_PLUS_A`` ordering, no partial pivoting
  (``diag_pivot_thresh=0``, valid for SPD matrices) in symmetric mode: ~5× faster and ~half the
  memory of scipy's default COLAMD ordering on the hex20 tube.

The same factor is reused for Φ_R = −K_II⁻¹ K_IA (Eq 12). BLAS threads are capped at one in
the Lanczos phase: two thread pools on two cores halve its speed.
"""

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

try:  # optional fast path
    from sksparse.cholmod import cholesky as _cholmod
except ImportError:  # pragma: no cover - depends on the machine
    _cholmod = None


@dataclass(frozen=True)
class Factor:
    """A factorization of an SPD matrix: ``solve(b)`` for b of shape (n,) or (n, k)."""

    method: str
    solve: Callable[[np.ndarray], np.ndarray]


def factorize(a: sp.spmatrix, method: str = "auto") -> Factor:
    """Factorize SPD ``a``: ``auto`` picks CHOLMOD when available, else SuperLU with the
    symmetric minimum-degree ordering; ``superlu-colamd`` is scipy's default (the baseline)."""
    a = sp.csc_matrix(a)
    if method == "auto":
        method = "cholmod" if _cholmod is not None else "superlu-mmd"
    if method == "cholmod":
        f = _cholmod(a)
        return Factor(method, f)
    if method == "superlu-mmd":
        lu = spla.splu(a, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    elif method == "superlu-colamd":
        lu = spla.splu(a)
    else:
        raise ValueError(f"factorization method = {method!r}; allowed: auto, cholmod, superlu-mmd, superlu-colamd")
    return Factor(method, lu.solve)


def lowest_modes(k: sp.spmatrix, m: sp.spmatrix, n_modes: int, factor: Factor | None = None, dense: bool = False):
    """Lowest ``n_modes`` eigenpairs of K φ = λ M φ (λ ascending, φ M-orthonormal).

    ``dense=True`` uses LAPACK on the full matrices (small models; allows every mode)."""
    if dense:
        lam, phi = sla.eigh(k.toarray(), m.toarray(), subset_by_index=[0, n_modes - 1])
        return lam, phi
    factor = factor or factorize(k)
    n = k.shape[0]
    op = spla.LinearOperator((n, n), matvec=factor.solve, dtype=float)
    with threadpool_limits(limits=1, user_api="blas"):
        # a seeded start vector: ARPACK's own is random per process, and byte-identical
        # modal files across runs need identical round-off
        v0 = np.random.default_rng(0).standard_normal(n)
        lam, phi = spla.eigsh(k, k=n_modes, M=m, sigma=0.0, which="LM", OPinv=op, v0=v0)
    order = np.argsort(lam)
    lam, phi = lam[order], phi[:, order]
    # ARPACK's vectors are M-orthonormal to its tolerance; renormalize exactly (Eq 12: Φᵀ M Φ = I).
    phi = phi / np.sqrt(np.einsum("ik,ik->k", phi, m @ phi))
    return lam, phi
