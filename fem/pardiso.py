"""Intel MKL PARDISO for a real symmetric positive-definite matrix, through ctypes.

PARDISO (Schenk & Gärtner, Future Gener. Comput. Syst. 20 (2004) 475; the MKL build) is the
sparse direct solver of several commercial FE codes and one of CalculiX's. It is used when the
``mkl`` wheel is installed (``pip install -e ".[pardiso]"``, x86-64 only); the library is
looked for on first use (:func:`available`), not at import. Timings: ``docs/MEASUREMENTS.md``.

Matrix type 2 (real SPD): Cholesky P A Pᵀ = L Lᵀ in a given fill-reducing ordering (iparm[4] = 1)
or PARDISO's own METIS nested dissection, in its OpenMP version (iparm[1] = 3: the same
permutation as the serial METIS), the upper triangle passed in zero-based CSR (iparm[34] = 1),
or, where the DOF come in node-major runs, the block upper triangle of the node blocks in BSR
(iparm[36] = the block size): the analysis and the ordering then work on the node graph.
Phases: 12 analysis + factorization, 33 solve, 331 forward substitution (L⁻¹ P b), 333 backward
substitution (Pᵀ L⁻ᵀ y), −1 release. Conditional numerical reproducibility is on
(iparm[33] = the thread count of the factorization), so a run repeats bit for bit on a machine.
Optionally the factor and its solves in single precision (iparm[27] = 1; see
:class:`PardisoCholesky`). iparm indices below are zero-based, as in MKL's C interface. Failures
raise :class:`fem.errors.SolverError` with PARDISO's reason.
"""

import ctypes
import functools
import glob
import os
import sys
import weakref

import numpy as np
import scipy.sparse as sp

from fem.errors import SolverError

MTYPE_REAL_SPD = 2
# PARDISO error codes (MKL developer reference, pardiso "error" parameter)
ERRORS = {-1: "input inconsistent", -2: "not enough memory", -3: "reordering problem",
          -4: "zero pivot (the matrix is not positive definite)", -5: "unclassified internal error",
          -6: "reordering failed", -7: "diagonal matrix is singular", -8: "32-bit integer overflow",
          -9: "not enough memory for out-of-core", -10: "error opening out-of-core files",
          -11: "read/write error with out-of-core files", -12: "wrong pardiso_64 call"}


@functools.cache
def _mkl():
    """MKL's single dynamic library (from the ``mkl`` wheel in this environment, or the
    system), or None; looked for on first use, not at import."""
    names = sorted(glob.glob(os.path.join(sys.prefix, "lib", "libmkl_rt.so*")), key=len) + ["libmkl_rt.so.2"]
    for name in names:
        try:
            lib = ctypes.CDLL(name)
        except OSError:
            continue
        p, i32 = ctypes.POINTER, ctypes.c_int32
        lib.pardiso.argtypes = [p(ctypes.c_int64), p(i32), p(i32), p(i32), p(i32), p(i32), ctypes.c_void_p,
                                ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, p(i32), ctypes.c_void_p,
                                p(i32), ctypes.c_void_p, ctypes.c_void_p, p(i32)]
        lib.pardiso.restype = None
        lib.MKL_Get_Max_Threads.restype = ctypes.c_int
        return lib
    return None


def available() -> bool:
    """True when MKL's PARDISO can be loaded here."""
    return _mkl() is not None


def _upper_csr(a: sp.csr_matrix):
    """Zero-based CSR arrays (indptr, indices as int32; data) of the upper triangle of ``a``."""
    a = sp.csr_matrix(a)
    a.sort_indices()
    rows = np.repeat(np.arange(a.shape[0], dtype=np.int32), np.diff(a.indptr))
    keep = a.indices >= rows
    indptr = np.r_[0, np.cumsum(np.bincount(rows[keep], minlength=a.shape[0]))].astype(np.int32)
    return indptr, np.ascontiguousarray(a.indices[keep], dtype=np.int32), np.ascontiguousarray(a.data[keep])


def _upper_bsr(a: sp.spmatrix, block: int):
    """Zero-based BSR arrays (indptr, indices as int32; the blocks, row-major) of the block upper
    triangle of ``a`` (the block × block blocks on and right of the diagonal, each whole)."""
    a = sp.bsr_matrix(a, blocksize=(block, block))
    a.sort_indices()
    n = a.shape[0] // block
    rows = np.repeat(np.arange(n, dtype=np.int32), np.diff(a.indptr))
    keep = a.indices >= rows
    indptr = np.r_[0, np.cumsum(np.bincount(rows[keep], minlength=n))].astype(np.int32)
    return indptr, np.ascontiguousarray(a.indices[keep], dtype=np.int32), np.ascontiguousarray(a.data[keep])


class _Handle:
    """One PARDISO instance (its internal handle ``pt``) on the upper triangle of ``a``; memory is
    released with the object (phase −1), not at exit. ``perm``: a fill-reducing ordering (the new
    position of each row) to use, or None for PARDISO's own METIS, which then returns it in
    ``perm``. ``block`` > 1: a's rows come in node-major runs of that many, and PARDISO gets a
    in BSR form with block × block blocks (iparm[36]): its analysis and its own ordering work
    on the block graph, and ``perm`` is then the ordering of the blocks. ``single``: the matrix,
    the factor and the solves in single precision (iparm[27] = 1; the right-hand sides and the
    solutions are passed as float32, returned as float64)."""

    def __init__(self, a: sp.spmatrix, perm: np.ndarray | None = None, block: int = 1, single: bool = False):
        if not available():
            raise SolverError("MKL (libmkl_rt) is not loadable here")
        self.n_dof = a.shape[0]
        self.n = self.n_dof // block
        if block > 1:
            self._indptr, self._indices, self._data = _upper_bsr(a, block)
        else:
            self._indptr, self._indices, self._data = _upper_csr(a)
        self.dtype = np.float32 if single else np.float64
        self._data = self._data.astype(self.dtype, copy=False)
        self.pt = np.zeros(64, dtype=np.int64)
        self.iparm = np.zeros(64, dtype=np.int32)
        self.iparm[[0, 1, 9, 17, 18, 34, 36]] = [1, 3, 8, -1, -1, 1, block if block > 1 else 0]
        self.iparm[27] = int(single)
        self.iparm[33] = _mkl().MKL_Get_Max_Threads()
        self.perm = np.zeros(self.n, dtype=np.int32)
        self.iparm[4] = 2  # PARDISO's METIS, returned in perm
        if perm is not None:
            self.iparm[4] = 1
            self.perm[:] = perm
        weakref.finalize(self, _release, self.pt, self.iparm, self.n)

    def call(self, phase: int, b: np.ndarray) -> np.ndarray:
        b2 = np.asfortranarray(b.reshape(self.n_dof, -1), dtype=self.dtype)
        x = np.zeros_like(b2)
        _pardiso(self.pt, phase, self.n, self._data, self._indptr, self._indices, self.perm, b2.shape[1],
                 self.iparm, b2, x)
        return x.reshape(b.shape).astype(float, copy=False)


def nested_dissection(graph: sp.spmatrix) -> np.ndarray:
    """PARDISO's METIS nested-dissection ordering of the symmetric pattern ``graph`` (values
    unused): the new position of each row (analysis phase 11 only, iparm[4] = 2 returns it)."""
    h = _Handle(graph)
    h.call(11, np.zeros((h.n, 1)))
    return h.perm.copy()


class PardisoCholesky:
    """PARDISO's Cholesky factor of SPD ``a`` (sparse, n × n; only its upper triangle is read),
    in PARDISO's own ordering or in ``perm`` (the new position of each row).

    ``block`` > 1: a's rows are node-major runs of that many (a node's DOF together), and
    PARDISO factors it as a matrix of block × block node blocks (BSR input): the analysis and
    PARDISO's own METIS then see the node graph. A ``perm`` must then keep each node's DOF
    together (an expanded node ordering), else the scalar matrix is factored.

    ``single``: factor and solve in single precision (iparm[27] = 1): half the factor's memory,
    but only single-precision accuracy — a solve's backward error is of order ε₃₂ ≈ 6e-8 times
    a growth factor, so its relative residual ‖b − A x‖/‖b‖ is about ε₃₂ times A's conditioning
    (≈ 6e-5 on the 87 552-DOF tube's K_II, ≈ 6e-3 for its low modes' M φ), and iterative
    refinement against the double-precision A gains ≈ 3 digits per step there. It is the factor
    of :mod:`fem.solver`'s ``pardiso-mixed``, which refines its solves and modes in double.

    ``solve(b)`` = A⁻¹ b, ``forward(b)`` = L⁻¹ P b, ``backward(y)`` = Pᵀ L⁻ᵀ y, for b of shape
    (n,) or (n, k), as float64. Raises fem.errors.SolverError with PARDISO's reason if the
    factorization fails."""

    def __init__(self, a: sp.spmatrix, perm: np.ndarray | None = None, block: int = 1, single: bool = False):
        if block > 1 and a.shape[0] % block:
            block = 1
        if block > 1 and perm is not None:
            nodes = np.asarray(perm)[::block] // block
            if not np.array_equal(np.asarray(perm).reshape(-1, block), nodes[:, None] * block + np.arange(block)):
                block = 1
            else:
                perm = nodes
        self._h = _Handle(a, perm, block, single)
        self._h.call(12, np.zeros((a.shape[0], 1)))

    @property
    def nnz_factor(self) -> int:
        """Entries stored in L (PARDISO's iparm[17] after the factorization, in blocks of
        block × block for a block factorization)."""
        block = max(int(self._h.iparm[36]), 1)
        return int(self._h.iparm[17]) * block * block

    def solve(self, b):
        return self._h.call(33, np.asarray(b, dtype=float))

    def forward(self, b):
        return self._h.call(331, np.asarray(b, dtype=float))

    def backward(self, y):
        return self._h.call(333, np.asarray(y, dtype=float))


def _pardiso(pt, phase, n, data, indptr, indices, perm, nrhs, iparm, b, x):
    i32, err = ctypes.c_int32, ctypes.c_int32(0)
    one = ctypes.byref(i32(1))
    _mkl().pardiso(pt.ctypes.data_as(ctypes.POINTER(ctypes.c_int64)), one, one, ctypes.byref(i32(MTYPE_REAL_SPD)),
                 ctypes.byref(i32(phase)), ctypes.byref(i32(n)), data.ctypes.data, indptr.ctypes.data,
                 indices.ctypes.data, perm.ctypes.data, ctypes.byref(i32(nrhs)), iparm.ctypes.data,
                 ctypes.byref(i32(0)), b.ctypes.data, x.ctypes.data, ctypes.byref(err))
    if err.value != 0:
        raise SolverError(f"PARDISO phase {phase} failed: error {err.value} "
                           f"({ERRORS.get(err.value, 'unknown')})")


def _release(pt, iparm, n):
    _pardiso(pt, -1, n, np.zeros(0), np.zeros(1, np.int32), np.zeros(0, np.int32), np.zeros(0, np.int32), 1, iparm,
             np.zeros(1), np.zeros(1))
