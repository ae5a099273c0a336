"""Sparse generalized eigen-solver for the fixed-interface (cantilever) modes.

K_II φ = λ M_II φ, the lowest ``n`` modes by Lanczos (K_II is positive definite once A is
clamped). The factorization of K_II sets the cost; the measurements behind each choice below
are in ``docs/MEASUREMENTS.md`` (re-measured by ``bench/solver_speed.py``).

:func:`factorize` (``auto``: :func:`default_method`, the first of :func:`available_methods`, fastest
first, unless the environment's ``BRM_FACTORIZATION`` names one):

- a Cholesky factorization P K Pᵀ = L Lᵀ where one is installed: MKL's PARDISO
  (:mod:`fem.pardiso`), else CHOLMOD (scikit-sparse, supernodal). The fill-reducing ordering is
  nested dissection of the *node* graph when the DOF come in node-major runs
  (``dofs_per_node``), expanded to the DOF: the same fill as ordering the DOF graph, from a
  graph dofs_per_node² times smaller (PARDISO: its own METIS on the matrix of node blocks, which
  it is given in BSR form, the same permutation in one analysis). Lanczos then runs in standard
  mode on the symmetric C = L⁻¹ P M Pᵀ L⁻ᵀ (eigenvalues 1/λ, φ = Pᵀ L⁻ᵀ z): one M product per
  vector;
- otherwise SuperLU (``superlu-nd``) in the nested-dissection ordering of the node graph by
  :mod:`fem.ordering` (scipy alone), expanded to the DOF and applied to the matrix before a
  factorization in natural order, no partial pivoting (``diag_pivot_thresh=0``, valid for SPD
  matrices), in symmetric mode, solving all columns of a block in one call. An LU factor has
  no half solves, so Lanczos runs on the shift-invert operator S = K⁻¹ M, self-adjoint in the
  M inner product ⟨x, y⟩_M = xᵀ M y (eigenvalues 1/λ, eigenvectors φ themselves): one solve
  and one M product per vector. ``superlu-mmd``
  (SuperLU's own symmetric minimum degree, ``MMD_AT_PLUS_A``) and ``superlu-colamd`` (scipy's
  default) are kept as baselines. A :class:`Factor` with only ``solve`` from elsewhere
  (:mod:`fem.assembled`'s block elimination) takes the same path.

Either way the recurrence is block Lanczos (block size ``BLOCK_SIZE``, full reorthogonalization,
thick restart: Golub & Van Loan, Matrix Computations, 4th ed., ch. 10, with Stewart's
Krylov–Schur restart, SIAM J. Matrix Anal. Appl. 23 (2002) 601), on C in the Euclidean inner
product or on S in the M one. A block of b ≥ 2 random vectors holds both copies of each exactly
degenerate pair of the axisymmetric tube directly (single-vector ARPACK sees the second copy
only through round-off), and a solve costs less per vector on a block. It stops when the wanted
modes have converged and every further Ritz value is either converged or provably outside the
group window of the last wanted one (``group_rtol``; the Ritz residual in the operator's own
inner product bounds the distance to an eigenvalue): a pair cut by ``n_modes`` is returned
whole, and no extra mode is converged for nothing. If it stagnates, ARPACK on the same operator.

``pardiso-mixed`` (an explicit choice): PARDISO's Cholesky factor in single
precision (half the factor's memory, a cheaper factorization and half solves), and double
precision recovered against the true K and M: block Lanczos on the single-precision C̃ to
MIXED_LANCZOS_TOL, then Rayleigh–Ritz in double on its whole basis, enlarged by the
single-precision solves of the Ritz residuals (Davidson; Morgan & Scott, SIAM J. Sci. Stat.
Comput. 7 (1986) 817) until every wanted Ritz pair passes the double path's own stop test (the
residual on C to BLOCK_TOL, evaluated as ‖Kφ − λMφ‖_K⁻¹/√λ with the single factor for K⁻¹, to
its ~1e-4 relative accuracy); its ``solve`` is iterative refinement against the true matrix to
MIXED_SOLVE_RTOL. So it meets the same bounds as ``pardiso`` (frequencies within the Ritz
residual bound BLOCK_TOL of an eigenvalue, the same eigen residuals and Φᵀ M Φ = I); it has
no double-precision half solves (``forward``/``backward`` None, so :mod:`fem.assembled` takes
its ``solve``). A matrix too ill-conditioned for a single-precision factor is refused with a
SolverError naming ``pardiso`` (the factorization fails, or a refinement stalls): e.g. the
coarse solid on a 0.1 m × 10° elastic patch of 1e6 N/m³, the soft corner of the attachment
fit's range.

``pardiso-auto`` (what ``auto`` picks where MKL is installed): ``pardiso-mixed`` for a matrix
of at least MIXED_MIN_DOF rows, where the single-precision factorization saves more than the
refinement costs, else ``pardiso``; and where single precision refuses (the factorization, the
eigen refinement or a refined solve), the double-precision ``pardiso`` factor of the same
matrix from then on (:class:`FallbackFactor`). The Factor's ``method`` says which was used:
``pardiso-mixed``, ``pardiso``, or ``pardiso (single precision refused: …)`` (``pardiso-mixed,
then pardiso (…)`` where a result of the single factor came before the refusal), so a result's
``factor_method`` names it. Where a factor is kept for many right-hand sides (:mod:`fem.assembled`'s
interior factors), :func:`kept_method` takes ``pardiso`` instead: each refined solve costs about
four single-precision ones, and the block elimination wants the double half solves.

The same factor is reused for Φ_R = −K_II⁻¹ K_IA (Eq 12). The factorization uses every core;
the Lanczos phase runs with every BLAS pool at one thread (two pools on two cores oversubscribe).
MKL and CHOLMOD are looked for on first use, not at import.
"""

import functools
import os
from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import ThreadpoolController, threadpool_limits

from fem import pardiso
from fem.ordering import nested_dissection
from brm_kernel.errors import not_allowed
from fem.errors import FEInputError, SolverError

# ARPACK tolerance (the fallback) on the Ritz residual relative to the Ritz value: machine
# precision, since a looser one let ARPACK skip the partner of a degenerate pair.
LANCZOS_TOL = 0.0
# Block Lanczos: block size, and the Ritz residual allowed relative to the Ritz value μ = 1/λ,
# chosen to leave the eigen residual ‖Kφ − λMφ‖/‖Kφ‖ well inside the 1e-8 the self-checks
# require (docs/MEASUREMENTS.md): ‖C z − μ z‖ on C (Cholesky paths, the residual's K-norm in φ)
# to BLOCK_TOL, ‖S φ − μ φ‖_M on S = K⁻¹M (LU paths, the weaker M-norm) to BLOCK_TOL_M.
BLOCK_SIZE = 6
BLOCK_TOL = 1e-10
BLOCK_TOL_M = 1e-12
# Block applications after which block Lanczos gives up (the 90k-DOF tube needs 12) and the
# solve falls back to ARPACK on the same operator: a stagnating residual must not hang the run.
BLOCK_MAX_STEPS = 200
# Mixed precision (``pardiso-mixed``): the single-precision Lanczos's stop tolerance (the
# single factor's own operator is accurate to ~1e-4 on the tube, so a tighter one buys nothing
# that the double-precision steps do not redo); the relative residual at which its refined
# solves stop, and the largest one accepted where the refinement stalls (_refined_solve); the
# refinement steps allowed for either before the matrix is refused as too ill-conditioned for
# a single-precision factor.
MIXED_LANCZOS_TOL = 1e-5
MIXED_SOLVE_RTOL = 1e-13
MIXED_SOLVE_STALL = 1e-10
MIXED_MAX_STEPS = 10
# ``pardiso-auto`` takes mixed precision from this many rows of the matrix up, double below: the
# single-precision factorization saves less than the refinement costs on the 36 144- and
# 59 712-DOF solids, more on the 87 552-DOF target (docs/MEASUREMENTS.md).
MIXED_MIN_DOF = 80_000
# Ritz values this far (relative) below the group window's edge are refined with the wanted ones,
# so that the window is decided on double-precision values: the basis holds each Ritz pair of
# the single-precision Lanczos to ~3e-8 of its double value on the tube.
MIXED_GROUP_MARGIN = 1e-3


class _NotConverged(SolverError):
    """Block Lanczos reached BLOCK_MAX_STEPS without meeting BLOCK_TOL."""


class SinglePrecisionRefused(SolverError):
    """A single-precision factor cannot serve this matrix (``pardiso-mixed``): ``why`` says where;
    the message names the double-precision method."""

    def __init__(self, why: str):
        super().__init__(f"pardiso-mixed: {why}; use factorization method pardiso")
        self.why = why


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


@functools.cache
def _cholmod():
    """scikit-sparse's ``cholmod`` module, or None, imported on first use (not when this module
    is). OpenBLAS reads OPENBLAS_CORETYPE only while it loads, so the variable is set (unless the
    user set it) just around the import."""
    coretype = None if "OPENBLAS_CORETYPE" in os.environ else _openblas_coretype()
    if coretype:
        os.environ["OPENBLAS_CORETYPE"] = coretype
    try:
        from sksparse import cholmod
    except ImportError:  # pragma: no cover - depends on the machine
        cholmod = None
    finally:
        if coretype:
            del os.environ["OPENBLAS_CORETYPE"]
    return cholmod


METHODS = ("pardiso-auto", "pardiso", "pardiso-mixed", "cholmod", "superlu-nd", "superlu-mmd", "superlu-colamd")
PARDISO = ("pardiso-auto", "pardiso", "pardiso-mixed")
# the optional fast paths and what installs them
OPTIONAL = {**{m: 'MKL (pip install -e ".[pardiso]", x86-64 only)' for m in PARDISO},
            "cholmod": 'scikit-sparse (pip install -e ".[cholmod]", needs libsuitesparse-dev)'}
# the methods whose fill-reducing ordering fill_ordering computes (and factorize can reuse)
PRE_ORDERED = PARDISO + ("cholmod", "superlu-nd")


@dataclass(frozen=True)
class Factor:
    """A factorization of an SPD matrix A: ``solve(b)`` = A⁻¹ b for b of shape (n,) or (n, k).

    A Cholesky factor P A Pᵀ = L Lᵀ also carries the half solves ``forward(b)`` = L⁻¹ P b and
    ``backward(y)`` = Pᵀ L⁻ᵀ y (A⁻¹ = backward ∘ forward); they are None for an LU factor.
    A mixed-precision factor (``pardiso-mixed``) has neither: ``single`` is its single-precision
    :class:`fem.pardiso.PardisoCholesky` of A (``solve``, ``forward``, ``backward`` to single
    accuracy), and ``solve`` refines against A itself. ``pardiso-auto``'s :class:`FallbackFactor`
    has the same attributes."""

    method: str
    solve: Callable[[np.ndarray], np.ndarray]
    forward: Callable[[np.ndarray], np.ndarray] | None = None
    backward: Callable[[np.ndarray], np.ndarray] | None = None
    single: object = None


def _run_length(a: sp.spmatrix, dofs_per_node: int) -> int:
    """d = dofs_per_node where ``a``'s DOF can be node-major runs of d, else 1."""
    return dofs_per_node if dofs_per_node > 1 and a.shape[0] % dofs_per_node == 0 else 1


def _node_graph(a: sp.csr_matrix, dofs_per_node: int):
    """(graph, d): the node graph of ``a`` when its DOF come in node-major runs of d =
    dofs_per_node (else the DOF graph, d = 1), as the union of the direction-diagonal
    sub-patterns a[i::d, i::d]; a node coupling absent from all of them would only cost fill,
    never accuracy."""
    d = _run_length(a, dofs_per_node)
    return sum(abs(a[i::d][:, i::d]) for i in range(d)), d


def _expand(order: np.ndarray, d: int) -> np.ndarray:
    """A node ordering (either direction) as the ordering of the node-major DOF."""
    return (order[:, None] * d + np.arange(d)).ravel()


def _symmetric_permutation(a: sp.csr_matrix, p: np.ndarray) -> sp.csc_matrix:
    """a[p][:, p] of symmetric ``a`` as CSC with sorted indices, by two row selections and one
    transposition (for symmetric a, (a[p])ᵀ = a[:, p]): no index sort, no CSR → CSC copy."""
    return a[p].T.tocsr()[p].T


def _resolve(method: str) -> str:
    if method == "auto":
        method = default_method()
    if method in OPTIONAL and method not in available_methods():
        raise FEInputError(f"factorization method = {method!r} needs {OPTIONAL[method]}, which is not importable "
                           f"here; allowed here: auto, {', '.join(available_methods())}")
    return method


def fill_ordering(a: sp.spmatrix, method: str = "auto", dofs_per_node: int = 1) -> tuple | None:
    """(method, DOF ordering) of the paths that order the node graph themselves (PARDISO, CHOLMOD,
    ``superlu-nd``) for ``a``'s sparsity pattern, to hand to :func:`factorize` for further
    matrices of the same pattern (a model whose stiffness changes only in value, e.g. attachment
    springs); None for ``superlu-mmd`` and ``superlu-colamd``, which order inside SuperLU."""
    method = _resolve(method)
    if method not in PRE_ORDERED:
        return None
    graph, d = _node_graph(sp.csr_matrix(a), dofs_per_node)
    if method in PARDISO:
        return method, _expand(pardiso.nested_dissection(graph), d)
    if method == "superlu-nd":
        return method, _expand(nested_dissection(graph), d)
    return method, _expand(_cholmod().analyze(graph.tocsc(), mode="simplicial").P(), d)  # CHOLMOD's default ordering


def restricted_ordering(ordering: tuple, kept: np.ndarray) -> tuple:
    """The :func:`fill_ordering` of a[kept][:, kept] that ``ordering`` (one of a) induces: the
    ``kept`` DOF (ascending indices of a) in the order it eliminates them, renumbered 0..len(kept)−1.
    Its filled graph is a subgraph of a's (a fill path in a[kept][:, kept] is one in a), e.g. a
    clamped region's K_II ordered by the free body's K ordering."""
    method, p = ordering
    position = np.full(p.size, -1)
    position[kept] = np.arange(kept.size)
    q = position[p]
    return method, q[q >= 0]


def factorize(a: sp.spmatrix, method: str = "auto", dofs_per_node: int = 1, ordering: tuple | None = None) -> Factor:
    """Factorize the SPD matrix ``a``.

    Parameters
    ----------
    a : sparse symmetric positive-definite matrix (n × n).
    method : ``auto`` (``pardiso-auto``, else CHOLMOD, where installed, else ``superlu-nd``), or
        one of :data:`METHODS`; ``superlu-mmd`` and ``superlu-colamd`` (scipy's default) are
        baselines; ``pardiso-mixed``: PARDISO in single precision, refined in double;
        ``pardiso-auto``: that from MIXED_MIN_DOF rows up, else and where it refuses ``pardiso``
        (module docstring).
    dofs_per_node : a's DOF are node-major runs of this many (as :mod:`fem.assembly` numbers
        them); PARDISO, CHOLMOD and ``superlu-nd`` then order the node graph.
    ordering : a :func:`fill_ordering` of a matrix with a's pattern, reused (its method then
        applies).

    Returns
    -------
    Factor (a :class:`FallbackFactor` for ``pardiso-auto`` from MIXED_MIN_DOF rows): ``solve(b)``
    = a⁻¹ b, and the half solves for a Cholesky factor; ``method`` the one used.

    Raises FEInputError for an unknown or uninstalled method, SolverError if PARDISO fails
    (SinglePrecisionRefused where ``pardiso-mixed``'s single precision cannot serve a)."""
    method = ordering[0] if ordering is not None else _resolve(method)
    d = _run_length(a, dofs_per_node)
    if method in PRE_ORDERED:
        a = sp.csr_matrix(a)
        if ordering is not None:
            method, p = ordering
        elif method in PARDISO and d > 1:
            p = None  # PARDISO orders the node blocks itself: fill_ordering's permutation, one analysis
        else:
            method, p = fill_ordering(a, method, dofs_per_node)
    if method == "pardiso-auto":
        return FallbackFactor(a, p, d) if a.shape[0] >= MIXED_MIN_DOF else _pardiso_factor(a, p, d)
    if method == "pardiso":
        return _pardiso_factor(a, p, d)
    if method == "pardiso-mixed":
        return _mixed_factor(a, p, d)
    if method == "cholmod":
        f = _cholmod().cholesky(_symmetric_permutation(a, p), mode="supernodal", ordering_method="natural")
        perm = p[f.P()]  # A[perm][:, perm] = L Lᵀ (f.P() is the identity for the natural order)

        def solve(b):
            x = np.empty_like(b, dtype=float)
            x[p] = f(b[p])
            return x

        def backward(y):
            x = np.empty_like(y, dtype=float)
            x[perm] = f.solve_Lt(y, use_LDLt_decomposition=False)
            return x

        return Factor(method, solve, lambda b: f.solve_L(b[perm], use_LDLt_decomposition=False), backward)
    if method not in ("superlu-nd", "superlu-mmd", "superlu-colamd"):
        raise FEInputError.bad_value("factorization method", method, f"auto, {', '.join(METHODS)}")
    # SPD: no partial pivoting (diag_pivot_thresh = 0), the column order applied to the rows too
    spd = {"diag_pivot_thresh": 0.0, "options": {"SymmetricMode": True}}
    try:
        if method == "superlu-nd":
            lu = spla.splu(_symmetric_permutation(a, p), permc_spec="NATURAL", **spd)
        elif method == "superlu-mmd":
            lu = spla.splu(sp.csc_matrix(a), permc_spec="MMD_AT_PLUS_A", **spd)
        else:
            lu = spla.splu(sp.csc_matrix(a))
    except (MemoryError, RuntimeError) as e:
        if isinstance(e, RuntimeError) and "MALLOC" not in str(e).upper():
            raise
        raise MemoryError(factor_memory_message(method, a)) from None  # an environment failure: exit 74

    def solve_lu(b):  # all columns at once, on one BLAS thread (docs/MEASUREMENTS.md)
        b = np.asarray(b, dtype=float)
        with one_blas_thread()():
            if method != "superlu-nd":
                return lu.solve(b)
            x = np.empty_like(b)
            x[p] = lu.solve(b[p])
            return x

    return Factor(method, solve_lu)


def _pardiso_factor(a: sp.csr_matrix, p: np.ndarray | None, d: int) -> Factor:
    """``pardiso``'s Factor of ``a`` in the ordering ``p`` (None: PARDISO's own, of the node blocks
    of d DOF)."""
    f = pardiso.PardisoCholesky(a, p, block=d)
    return Factor("pardiso", f.solve, f.forward, f.backward)


def _mixed_factor(a: sp.csr_matrix, p: np.ndarray | None, d: int) -> Factor:
    """``pardiso-mixed``'s Factor of ``a`` (as :func:`_pardiso_factor`); SinglePrecisionRefused
    where the single-precision factorization fails."""
    try:
        f = pardiso.PardisoCholesky(a, p, block=d, single=True)
    except SolverError as e:  # e.g. a soft elastic patch's nearly singular K_II: error -13 here
        raise SinglePrecisionRefused(f"the single-precision factorization failed ({e}): the matrix is too "
                                     f"ill-conditioned for a single-precision factor") from None
    return Factor("pardiso-mixed", functools.partial(_refined_solve, a, f), single=f)


class FallbackFactor:
    """``pardiso-auto``'s factor of the SPD ``a`` (module docstring): ``pardiso-mixed``'s, and from
    the first SinglePrecisionRefused on (its factorization, :func:`lowest_modes`' refinement of
    the modes, or a refined :meth:`solve`) ``pardiso``'s, factored then. The attributes of a
    :class:`Factor`, of the factor in use; ``method`` names it (``pardiso-mixed``, or
    ``pardiso (single precision refused: why)``, ``pardiso-mixed, then pardiso (…)`` where
    the single factor gave a result before), ``refused`` the reason or None."""

    def __init__(self, a: sp.csr_matrix, p: np.ndarray | None, d: int):
        self._matrix, self._used, self.refused = (a, p, d), False, None
        try:
            self._factor = _mixed_factor(a, p, d)
        except SinglePrecisionRefused as e:
            why = e.why
        else:
            return
        self.fall_back(why)

    def fall_back(self, why: str) -> None:
        """Replace the single-precision factor by the double-precision one (``why``: the refusal).
        Where that factorization fails too, its SolverError is raised here and again by every
        later use of this factor."""
        self._factor, self.refused = None, why  # released before the double factor is made
        try:
            self._factor = _pardiso_factor(*self._matrix)
        except SolverError as e:
            self._factor = e
            raise

    def _in_use(self):
        if isinstance(self._factor, SolverError):  # the double factorization failed (fall_back)
            raise self._factor
        return self._factor

    def used(self) -> None:
        """Record that a result came from the single-precision factor."""
        self._used = True

    @property
    def method(self) -> str:
        if self.refused is None:
            return "pardiso-mixed"
        return f"{'pardiso-mixed, then ' if self._used else ''}pardiso (single precision refused: {self.refused})"

    def __getattr__(self, name: str):
        if name in ("forward", "backward", "single"):  # the factor in use's (None where it has none)
            return getattr(self._in_use(), name)
        raise AttributeError(name)

    def solve(self, b: np.ndarray) -> np.ndarray:
        if self.refused is None:
            try:
                x = self._factor.solve(b)
            except SinglePrecisionRefused as e:
                why = e.why
            else:
                self.used()
                return x
            self.fall_back(why)
        return self._in_use().solve(b)


def _single_solve(single, r: np.ndarray) -> np.ndarray:
    """``single``'s solve of the double-precision columns r, each scaled to its largest entry
    so that a small residual stays inside float32's range."""
    scale = np.abs(r).max(axis=0)
    scale[scale == 0.0] = 1.0
    return single.solve(r / scale) * scale


def _refined_solve(a: sp.spmatrix, single, b: np.ndarray) -> np.ndarray:
    """a⁻¹ b by iterative refinement in double against ``a`` with its single-precision factor
    ``single``: each step gains the single factor's digits (~3–4 on the tube and the shell), until
    every column's relative residual ‖b − a x‖/‖b‖ is at most MIXED_SOLVE_RTOL or stops falling
    (a step gains less than a factor 10: the round-off of b − a x in double, where a double
    factor's own solve ends too, 3e-14 on the tube's Φ_R, 3e-13 on the coarse shell). SolverError
    if it stops above MIXED_SOLVE_STALL or runs MIXED_MAX_STEPS steps (a matrix too
    ill-conditioned for a single-precision factor)."""
    b = np.asarray(b, dtype=float)
    rhs = b.reshape(b.shape[0], -1)
    norm = np.linalg.norm(rhs, axis=0)
    norm[norm == 0.0] = 1.0
    x, r, last = np.zeros_like(rhs), rhs, np.inf
    worst = np.inf
    for _ in range(MIXED_MAX_STEPS):
        x += _single_solve(single, r)
        r = rhs - a @ x
        worst = (np.linalg.norm(r, axis=0) / norm).max()
        if worst <= MIXED_SOLVE_RTOL or (worst > 0.1 * last and worst <= MIXED_SOLVE_STALL):
            return x.reshape(b.shape)
        if worst > 0.1 * last:
            break
        last = worst
    raise SinglePrecisionRefused(f"the refined solve stopped at a relative residual of {worst:.2g} (at most "
                                 f"{MIXED_SOLVE_STALL:g} allowed): the matrix is too ill-conditioned for a "
                                 f"single-precision factor")


@functools.cache
def one_blas_thread():
    """A context limiting the BLAS pools to one thread, from threadpoolctl's scan of the loaded
    libraries made once (threadpool_limits rescans them on every call): for small dense work and
    SuperLU's multi-column solves, where two pools on two shared cores oversubscribe. Libraries
    loaded after the first call (MKL, CHOLMOD's OpenBLAS) are not limited by it."""
    return functools.partial(ThreadpoolController().limit, limits=1, user_api="blas")


def default_method() -> str:
    """What ``auto`` picks: the environment's ``BRM_FACTORIZATION`` when set (one of METHODS, e.g.
    ``superlu-mmd`` to time the fallback on a machine that has MKL, ``pardiso`` for double
    precision throughout), else the fastest available (``pardiso-auto`` where MKL is)."""
    chosen = os.environ.get("BRM_FACTORIZATION")
    if chosen is None:
        return available_methods()[0]
    if chosen not in METHODS:
        raise FEInputError(not_allowed("BRM_FACTORIZATION", chosen, f"one of {', '.join(METHODS)}"))
    return chosen


def factor_memory_message(method: str, a) -> str:
    """The out-of-memory line of a factorization of ``a``: the memory it needs, by the estimate
    of fem.model (a factor of about five times K's nonzeros, 12 bytes each)."""
    need = 5 * a.nnz * 12
    return (f"the {method} factorization of the {a.shape[0]}-DOF stiffness ({a.nnz} nonzeros) could not allocate its "
            f"factor, roughly {need / 2**30:.3g} GiB; free memory, raise the address-space limit or use a coarser mesh")


def available_methods() -> list:
    """The factorization methods usable on this machine, fastest first (``auto`` picks it):
    ``pardiso-auto`` first, then its two precisions as explicit choices."""
    usable = {**{m: pardiso.available() for m in PARDISO}, "cholmod": _cholmod() is not None}
    return [m for m in METHODS if usable.get(m, True)]


def kept_method(method: str) -> str:
    """The method for a factor kept and reused for many right-hand sides (:mod:`fem.assembled`'s
    interior factors, solved for couplings, Krylov bases and every placement): ``auto`` or
    ``pardiso-auto`` as ``pardiso`` where that is what they pick, as a mixed-precision factor
    refines each solve (about four single-precision solves) and has no double half solves for
    the block elimination; any other method as given (an explicit ``pardiso-mixed`` stays)."""
    method = _resolve(method)
    return "pardiso" if method == "pardiso-auto" else method


def _block_lanczos(apply: Callable[[np.ndarray], np.ndarray], n: int, n_wanted: int,
                   block: int = BLOCK_SIZE, tol: float = BLOCK_TOL, group_rtol: float = 0.0,
                   max_dim: int | None = None, max_steps: int | None = None,
                   inner: Callable[[np.ndarray], np.ndarray] | None = None, images: bool = False,
                   start: np.ndarray | None = None):
    """(μ descending, z) the ``n_wanted`` largest eigenpairs of an n × n operator S self-adjoint
    in the inner product ⟨x, y⟩ = xᵀ B y, by block Lanczos from a seeded random block, plus the
    further eigenpairs within ``group_rtol`` (relative) of the n_wanted-th, so that a degenerate
    group is never cut. ``start`` (n, ≤ block): approximations of the wanted eigenvectors (e.g.
    another mesh's modes) as the first columns of the start block, the rest random; the same
    stop test decides convergence, so only the number of block steps changes.

    ``inner`` is the SPD B (an (n, b) block → B times it; None: B = I), and ``apply`` maps the
    B-image of an (n, b) block of vectors to their image under S: C itself for a symmetric C
    (B = I), K⁻¹ for S = K⁻¹ M (B = M). The basis V is kept B-orthonormal (classical
    Gram–Schmidt against the recurrence's blocks, then once more against all of V, with the
    stored U = B V: one B product per vector, no more), so S V = V H + Q R Eᵀ holds with
    H = Uᵀ S V = Vᵀ B S V formed explicitly, Q the next B-orthonormal block and E the last block
    of columns: the B-norm residual of a Ritz pair (θ, V y) is ‖R y_last‖ without a solve, and a
    true eigenvalue lies within it of θ (S self-adjoint in B). z is B-orthonormal. When V would
    exceed ``max_dim`` columns (default 2 n_wanted + 16 block) it is restarted on its
    n_wanted + 2 block leading Ritz vectors (thick restart), and Q carries on. For n ≤ max_dim,
    S is formed column by column and solved densely. Raises _NotConverged after ``max_steps``
    (default BLOCK_MAX_STEPS) block applications.

    ``images``: ``apply`` returns the pair (S x, T x) for a linear map T (the Cholesky paths'
    backward solve φ = Pᵀ L⁻ᵀ z), and T z is returned instead of z, combined from the stored
    images of the basis (kept through restarts) without applying T again."""
    max_dim = max_dim or 2 * n_wanted + 16 * block
    max_steps = BLOCK_MAX_STEPS if max_steps is None else max_steps
    if n <= max_dim:
        t = None
        if inner is None:
            s = apply(np.eye(n))
            s, t = s if images else (s, None)
            mu, z = np.linalg.eigh(s)
        else:
            b = inner(np.eye(n))
            a = b @ apply(b)  # B S, symmetric
            try:
                mu, z = sla.eigh((a + a.T) / 2, b)
            except np.linalg.LinAlgError:  # B only semidefinite (massless DOF): ARPACK's shift-invert takes it
                raise _NotConverged("dense B-inner-product eigenproblem: B is not positive definite") from None
        mu, z = mu[::-1], z[:, ::-1]
        count = _with_partners(mu, n_wanted, group_rtol)
        return mu[:count], (z if t is None else t @ z)[:, :count]
    keep = n_wanted + 2 * block
    v = np.empty((n, max_dim), order="F")
    u = v if inner is None else np.empty((n, max_dim), order="F")
    x = np.empty((n, max_dim), order="F") if images else None  # T V
    first = np.random.default_rng(0).standard_normal((n, block))
    if start is not None:
        first[:, :min(block, start.shape[1])] = start[:, :block]
    v[:, :block], u[:, :block], _ = _orthonormal(first, inner)
    h = np.zeros((max_dim, max_dim))
    # V[:, :m] have their images in H; S V[:, m:m+b] lies in span V[:, lo:] in exact arithmetic.
    m = lo = 0
    for _ in range(max_steps):
        w = apply(u[:, m:m + block])
        if images:
            w, x[:, m:m + block] = w
        # The recurrence against V[:, lo:] (the last two blocks, or all columns after a restart),
        # then one pass against the whole basis: together the B-coefficients of w on V.
        g = u[:, lo:m + block].T @ w
        r = w - v[:, lo:m + block] @ g
        c = u[:, :m + block].T @ r
        r -= v[:, :m + block] @ c
        c[lo:] += g
        h[:m, m:m + block], h[m:m + block, :m] = c[:m], c[:m].T
        h[m:m + block, m:m + block] = (c[m:] + c[m:].T) / 2
        lo, m = m, m + block
        q, bq, r = _orthonormal(r, inner)
        theta, y = np.linalg.eigh(h[:m, :m])
        theta, y = theta[::-1], y[:, ::-1]
        if m >= n_wanted + block:
            # the wanted pairs and the next ``block`` (candidates for a group cut at n_wanted)
            res = np.linalg.norm(r @ y[m - block:m, :n_wanted + block], axis=0)
            count = _converged_count(theta[:n_wanted + block], res, n_wanted, tol, group_rtol)
            if count:
                return theta[:count], (v if x is None else x)[:, :m] @ y[:, :count]
        if m + block > max_dim:
            if u is not v:
                u[:, :keep] = u[:, :m] @ y[:, :keep]
            if x is not None:
                x[:, :keep] = x[:, :m] @ y[:, :keep]
            v[:, :keep] = v[:, :m] @ y[:, :keep]
            h[:] = 0.0
            h[:keep, :keep] = np.diag(theta[:keep])
            lo, m = 0, keep
        v[:, m:m + block], u[:, m:m + block] = q, bq
    raise _NotConverged(f"block Lanczos: {max_steps} block steps without reaching tol {tol}")


def _with_partners(mu: np.ndarray, n_wanted: int, group_rtol: float) -> int:
    """n_wanted plus the number of the following (descending) values within group_rtol of
    the n_wanted-th (none for group_rtol = 0)."""
    if group_rtol <= 0.0:
        return n_wanted
    edge = mu[n_wanted - 1] * (1.0 - group_rtol)
    return n_wanted + int(np.argmin(np.r_[mu[n_wanted:] >= edge, False]))


def _converged_count(theta: np.ndarray, res: np.ndarray, n_wanted: int, tol: float, group_rtol: float) -> int:
    """How many leading Ritz pairs to return (0: not yet): the wanted ones have converged
    (res ≤ tol θ) and every candidate beyond them is either converged, or provably outside the
    group window (a true eigenvalue lies within res of θ: θ + res below the window's edge)."""
    done = res <= tol * theta
    edge = theta[n_wanted - 1] * (1.0 - group_rtol)
    undecided = theta[n_wanted:] + res[n_wanted:] >= edge
    if not (done[:n_wanted].all() and np.all(done[n_wanted:] | ~undecided)):
        return 0
    return _with_partners(theta, n_wanted, group_rtol)


def _orthonormal(a: np.ndarray, inner: Callable[[np.ndarray], np.ndarray] | None):
    """(q, B q, r) with a = q r and qᵀ B q = I: thin Householder QR (scipy's economic mode, 2–3×
    faster than numpy's for n × 8; it stays orthonormal where a loses rank), then, for B ≠ I,
    one B product and two Cholesky passes on the Gram matrix (the second one removes the first
    one's round-off, of order ε cond(B))."""
    q, r = sla.qr(a, mode="economic", check_finite=False)
    if inner is None:
        return q, q, r
    bq = inner(q)
    for _ in range(2):
        g = q.T @ bq
        c = sla.cholesky((g + g.T) / 2, lower=False, check_finite=False)
        q = sla.solve_triangular(c, q.T, trans="T", lower=False, check_finite=False).T
        bq = sla.solve_triangular(c, bq.T, trans="T", lower=False, check_finite=False).T
        r = c @ r
    return q, bq, r


def _mixed_precision_modes(k: sp.spmatrix, m: sp.spmatrix, n_modes: int, single, group_rtol: float, tol: float,
                           start: np.ndarray | None = None):
    """(λ, φ) unsorted for a ``pardiso-mixed`` factor (module docstring). Block Lanczos on the
    single-precision C̃ = L̃⁻¹ P M Pᵀ L̃⁻ᵀ to MIXED_LANCZOS_TOL (ARPACK on C̃ if it stagnates),
    keeping the backward images S of its blocks (and K S); then, in double with the true
    K and M, Rayleigh–Ritz on span S (Sᵀ M S y = θ Sᵀ K S y, λ = 1/θ; S is nearly K-orthonormal)
    and, while a wanted Ritz pair fails the double path's test ‖Kφ − λMφ‖_K⁻¹/√λ ≤ ``tol`` (its
    residual on C relative to μ = 1/λ; K⁻¹ applied by the single factor), the single-precision
    solves of those residuals, K-orthonormalized against S, join it (Davidson). Besides the
    ``n_modes`` wanted pairs, every further Ritz pair within MIXED_GROUP_MARGIN below the group
    window (``group_rtol``) of the last wanted one is refined too, and the window is applied to
    the refined values (the single-precision Lanczos's stop tolerance is wider than the window,
    so it cannot decide a group). ``start``: approximate φ for the Lanczos's first block (as for the
    double path). SolverError after MIXED_MAX_STEPS enlargements."""
    n = k.shape[0]
    keep = 2 * n_modes + 16 * BLOCK_SIZE  # the Lanczos basis kept (_block_lanczos's max_dim)
    width = keep + MIXED_MAX_STEPS * (n_modes + BLOCK_SIZE)
    s, ks = np.empty((n, width), order="F"), np.empty((n, width), order="F")  # S and K S
    used = 0

    def apply(z):  # (C̃ z, φ = Pᵀ L̃⁻ᵀ z), the images kept while there is room (no restart yet)
        nonlocal used
        phi = single.backward(z)
        if used + z.shape[1] <= keep:
            s[:, used:used + z.shape[1]] = phi
        used += z.shape[1]
        return single.forward(m @ phi), phi

    try:
        mu, phi = _block_lanczos(apply, n, n_modes, tol=MIXED_LANCZOS_TOL, group_rtol=group_rtol, images=True,
                                 start=None if start is None else single.forward(k @ start))  # z = L̃ᵀ P φ
    except _NotConverged:
        c = spla.LinearOperator((n, n), matvec=lambda z: apply(z.reshape(n, -1))[0], dtype=float)
        mu, z = spla.eigsh(c, k=min(n_modes + 2, n - 1), which="LA", v0=np.random.default_rng(0).standard_normal(n),
                           tol=MIXED_LANCZOS_TOL)
        phi, used = single.backward(z), keep + 1
    j = used
    if used > keep:  # restarted (or ARPACK): the basis is the Ritz vectors' images alone
        j = phi.shape[1]
        s[:, :j] = phi
    ks[:, :j] = k @ s[:, :j]
    a, b = s[:, :j].T @ (m @ s[:, :j]), s[:, :j].T @ ks[:, :j]  # Sᵀ M S, Sᵀ K S, grown by blocks below
    for step in range(MIXED_MAX_STEPS + 1):
        theta, y = sla.eigh((a + a.T) / 2, (b + b.T) / 2)
        theta, y = theta[::-1], y[:, ::-1]
        # the wanted pairs, and every further one that could belong to the last one's group
        edge = theta[n_modes - 1] * (1.0 - group_rtol) * (1.0 - MIXED_GROUP_MARGIN)
        count = n_modes + int(np.argmin(np.r_[theta[n_modes:] >= edge, False]))
        y, lam = y[:, :count], 1.0 / theta[:count]
        y = y / np.sqrt(np.einsum("ij,ij->j", y, a @ y))  # φ = S y with φᵀ M φ = yᵀ (Sᵀ M S) y = 1
        phi = s[:, :j] @ y
        r = ks[:, :j] @ y - (m @ phi) * lam
        w = _single_solve(single, r)
        open_ = np.sqrt(np.abs(np.einsum("ij,ij->j", r, w)) / lam) > tol
        if not open_.any():
            count = _with_partners(theta, n_modes, group_rtol)
            return lam[:count], phi[:, :count]
        if step == MIXED_MAX_STEPS or j + open_.sum() > width:
            break
        w = w[:, open_]
        gram = sla.cho_factor((b + b.T) / 2)
        for _ in range(2):  # K-orthogonal to S (twice: the second pass removes the first one's round-off)
            w -= s[:, :j] @ sla.cho_solve(gram, ks[:, :j].T @ w)
        kw = k @ w
        try:
            c = sla.cholesky((w.T @ kw + kw.T @ w) / 2)
        except np.linalg.LinAlgError:
            break  # the corrections add nothing new: the single factor cannot take the residuals further
        i, j = j, j + w.shape[1]
        s[:, i:j] = sla.solve_triangular(c, w.T, trans="T").T
        ks[:, i:j] = sla.solve_triangular(c, kw.T, trans="T").T
        am, bk = s[:, :j].T @ (m @ s[:, i:j]), s[:, :j].T @ ks[:, i:j]  # the new columns of Sᵀ M S, Sᵀ K S
        a = np.block([[a, am[:i]], [am[:i].T, am[i:]]])
        b = np.block([[b, bk[:i]], [bk[:i].T, bk[i:]]])
    raise SinglePrecisionRefused(f"the Ritz pairs did not reach the double path's tolerance {tol:g} in "
                                 f"{MIXED_MAX_STEPS} refinement steps")


def _lanczos(k: sp.spmatrix, m: sp.spmatrix, n_modes: int, factor: Factor, group_rtol: float,
             tol_factor: float = 1.0, start: np.ndarray | None = None):
    """(λ, φ) unsorted, by block Lanczos from a seeded start (ARPACK's own is random per process,
    and byte-identical modal files across runs need identical round-off) or from ``start``
    (approximate φ, :func:`lowest_modes`): on C in the Euclidean
    inner product for a Cholesky factor, on S = K⁻¹ M in the M inner product for an LU one, to
    ``tol_factor`` × BLOCK_TOL or BLOCK_TOL_M. If it stagnates, ARPACK on the same operator
    (shift-invert for LU), which cannot tell where a group ends and is asked for two extra modes
    (at most n − 1 in all). A mixed-precision factor: :func:`_mixed_precision_modes`; where it
    refuses, a :class:`FallbackFactor` falls back to double precision and the modes are solved
    on that."""
    if factor.single is not None:
        # every returned pair to BLOCK_TOL whatever tol_factor: the refinement stops right at its
        # tolerance, where the Lanczos below overshoots it (a looser stop would loosen M_AE with it)
        try:
            modes = _mixed_precision_modes(k, m, n_modes, factor.single, group_rtol, BLOCK_TOL, start)
        except SinglePrecisionRefused as e:
            if not isinstance(factor, FallbackFactor):
                raise
            why = e.why
        else:
            if isinstance(factor, FallbackFactor):
                factor.used()
            return modes
        factor.fall_back(why)
    n = k.shape[0]
    if factor.forward is None:
        apply, inner, to_phi, tol = factor.solve, (lambda x: m @ x), None, BLOCK_TOL_M
    else:
        def apply(z):  # (C z, φ) = (L⁻¹ P M φ, Pᵀ L⁻ᵀ z), z of shape (n, b)
            phi = factor.backward(z)
            return factor.forward(m @ phi), phi
        inner, to_phi, tol = None, factor.backward, BLOCK_TOL
        if start is not None:
            start = factor.forward(k @ start)  # z = Lᵀ P φ, as K = Pᵀ L Lᵀ P
    try:
        mu, phi = _block_lanczos(apply, n, n_modes, tol=tol * tol_factor, group_rtol=group_rtol, inner=inner,
                                 images=to_phi is not None, start=start)
        return 1.0 / mu, phi
    except _NotConverged:
        n_arpack = min(n_modes + 2, n - 1)
        v0 = np.random.default_rng(0).standard_normal(n)
        if to_phi is None:
            op = spla.LinearOperator((n, n), matvec=factor.solve, dtype=float)
            return spla.eigsh(k, k=n_arpack, M=m, sigma=0.0, which="LM", OPinv=op, v0=v0, tol=LANCZOS_TOL)
        c = spla.LinearOperator((n, n), matvec=lambda z: apply(z)[0], dtype=float)
        mu, z = spla.eigsh(c, k=n_arpack, which="LA", v0=v0, tol=LANCZOS_TOL)
        return 1.0 / mu, to_phi(z)


def lowest_modes(k: sp.spmatrix, m: sp.spmatrix, n_modes: int, factor: Factor | None = None,
                 dense: bool = False, group_rtol: float = 0.0, tol_factor: float = 1.0,
                 start: np.ndarray | None = None):
    """Lowest ``n_modes`` eigenpairs of K φ = λ M φ.

    Parameters
    ----------
    k, m : sparse symmetric n × n stiffness (positive definite) and mass.
    n_modes : how many modes; followed by the modes whose λ lies within ``group_rtol``
        (relative) of the n_modes-th — the rest of a degenerate group that n_modes would cut
        (none for group_rtol = 0).
    factor : a :class:`Factor` of ``k`` to reuse (default: :func:`factorize` of k).
    dense : LAPACK on the full matrices (small models; allows every mode).
    tol_factor : ≥ 1, loosens block Lanczos's stop tolerance (BLOCK_TOL, BLOCK_TOL_M) by this
        factor, for modes wanted to fewer digits than a modal set's self-checks need (a Ritz
        value's error is second order in the residual, a vector's first order).

    Returns
    -------
    (λ, φ): λ = ω² (1/s²) ascending, shape (n,); φ (n_dof, n) with φᵀ M φ = I.

    >>> import scipy.sparse as sp
    >>> lam, phi = lowest_modes(sp.diags([4.0, 1.0, 9.0, 16.0]), sp.identity(4), 2, dense=True)
    >>> lam.round(12).tolist()
    [1.0, 4.0]
    """
    if dense:
        n_dense = min(n_modes + BLOCK_SIZE, k.shape[0])
        lam, phi = sla.eigh(k.toarray(), m.toarray(), subset_by_index=[0, n_dense - 1])
    else:
        factor = factor or factorize(k)
        with threadpool_limits(limits=1, user_api="blas"):
            lam, phi = _lanczos(k, m, n_modes, factor, group_rtol, tol_factor, start)
        order = np.argsort(lam)
        lam, phi = lam[order], phi[:, order]
        # ARPACK's vectors are orthonormal to its tolerance; renormalize exactly (Eq 12: Φᵀ M Φ = I).
        phi = phi / np.sqrt(np.einsum("ik,ik->k", phi, m @ phi))
    # the block-Lanczos stop rule's window, on μ = 1/λ (K is SPD: λ > 0), so both agree exactly
    count = _with_partners(1.0 / lam, n_modes, group_rtol)
    return lam[:count], phi[:, :count]
