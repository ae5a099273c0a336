"""Global sparse assembly of batched element matrices (no Python loop over elements).

Global DOF numbering: node-major, ``dof = node * dofs_per_node + local``; with 6 DOF per node
the local order is (tx, ty, tz, rx, ry, rz), with 3 it is (tx, ty, tz).

Assembly works on node blocks (dofs_per_node × dofs_per_node): the block sparsity pattern and
the map from element blocks to it are computed once per connectivity (:class:`Pattern`, one
sort of the node pairs: 9–36× fewer keys than scalar entries) and reused for every matrix on
the same mesh (K and M); the sum is one ``bincount`` pass in element order (deterministic)
straight into the data array of the scalar CSR pattern, then (A + Aᵀ)/2 by one gather of the
transposed positions, so entries (i, j) and (j, i) hold the same number: the result is exactly
symmetric (an entry whose element terms cancel keeps its round-off, ~1e-16 of the largest).
"""

import hashlib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp


def element_dofs(cells: np.ndarray, dofs_per_node: int) -> np.ndarray:
    """Global DOF indices (n_elements × nodes_per_element·dofs_per_node), node-major."""
    return (cells[:, :, None] * dofs_per_node + np.arange(dofs_per_node)).reshape(cells.shape[0], -1)


def _block_size(dofs: np.ndarray) -> int:
    """Largest b ≤ 6 such that the element DOF lists are whole aligned runs of b DOF
    (b·node + 0..b−1): the node-major layout of :func:`element_dofs` with b DOF per node."""
    for b in (6, 3, 2):
        if dofs.shape[1] % b == 0:
            runs = dofs.reshape(dofs.shape[0], -1, b)
            if np.all(runs[..., 0] % b == 0) and np.array_equal(runs, runs[..., :1] + np.arange(b)):
                return b
    return 1


@dataclass(frozen=True)
class NodeScalar:
    """Element matrices of the form m ⊗ I_c: one scalar matrix per element, the same for each of
    a node's c DOF components (a solid's consistent mass), stored as m alone.

    ``values``: (n_elements, nodes_per_element, nodes_per_element); ``components``: c."""

    values: np.ndarray
    components: int

    def dense(self) -> np.ndarray:
        """The element matrices (n_elements, nn·c, nn·c), node-major DOF."""
        ne, nn, _ = self.values.shape
        c = self.components
        out = np.zeros((ne, nn, c, nn, c))
        for i in range(c):
            out[:, :, i, :, i] = self.values
        return out.reshape(ne, nn * c, nn * c)


@dataclass(frozen=True)
class Pattern:
    """The sparsity pattern of one connectivity and the map from element-matrix entries to it.

    The block pattern (``block_indptr``, ``block_cols``: block CSR, sorted; ``block_rows``: the
    block row of each block) and ``inverse``, the global block of each element node-pair block
    (element-major order), give the scalar CSR pattern (:attr:`indptr`, :attr:`indices`: every
    entry of each coupled b × b node block), :attr:`entry_index` (element entries → CSR data)
    and :attr:`transpose` (CSR data → the data of the transposed entry)."""

    n_dof: int
    block: int
    nodes_per_element: int
    inverse: np.ndarray
    block_indptr: np.ndarray
    block_rows: np.ndarray
    block_cols: np.ndarray

    @classmethod
    def of(cls, dofs: np.ndarray, n_dof: int) -> "Pattern":
        b = _block_size(dofs)
        n_blocks = -(-n_dof // b)
        nodes = dofs[:, ::b].astype(np.int64) // b
        keys = (nodes[:, :, None] * n_blocks + nodes[:, None, :]).ravel()
        order = np.argsort(keys)
        sorted_keys = keys[order]
        first = np.r_[True, sorted_keys[1:] != sorted_keys[:-1]]
        unique = sorted_keys[first]
        inverse = np.empty_like(order)
        inverse[order] = np.cumsum(first) - 1
        rows, cols = np.divmod(unique, n_blocks)
        indptr = np.r_[0, np.cumsum(np.bincount(rows, minlength=n_blocks))]
        return cls(n_dof, b, nodes.shape[1], inverse, indptr, rows, cols)

    @cached_property
    def _layout(self):
        """(start, stride) per block: component (i, j) of block k sits at start[k] + i·stride[k]
        + j of the CSR data (each of block row R's b scalar rows holds b·(R's block count) entries)."""
        b, ptr, rows = self.block, self.block_indptr, self.block_rows
        first = ptr[rows]
        return b * b * first + b * (np.arange(rows.size) - first), b * (ptr[rows + 1] - first)

    @cached_property
    def _scalar(self):
        """(indptr, indices, transpose) of the scalar CSR pattern, by scipy's block → scalar and
        CSR → CSC conversions (the pattern is symmetric, so the CSC of the data positions lists,
        at the position of each entry (i, j), the position of entry (j, i))."""
        b, n_pad = self.block, self.block * (self.block_indptr.size - 1)
        ones = np.ones((self.block_cols.size, b, b), dtype=np.int8)
        a = sp.bsr_matrix((ones, self.block_cols, self.block_indptr), shape=(n_pad, n_pad)).tocsr()
        index = np.int32 if a.nnz < 2**31 else np.int64  # half the memory where it fits
        positions = sp.csr_matrix((np.arange(a.nnz, dtype=index), a.indices, a.indptr), shape=a.shape).tocsc()
        return a.indptr, a.indices, positions.data

    @property
    def indptr(self) -> np.ndarray:
        return self._scalar[0]

    @property
    def indices(self) -> np.ndarray:
        return self._scalar[1]

    @property
    def transpose(self) -> np.ndarray:
        """The CSR data position of entry (j, i) at the position of each entry (i, j)."""
        return self._scalar[2]

    @cached_property
    def entry_index(self) -> np.ndarray:
        """CSR data position of every element-matrix entry (n_elements, nn·b, nn·b), flattened in
        the element matrices' memory order (e, a, i, c, j): node pair (a, c), components (i, j)."""
        b, nn = self.block, self.nodes_per_element
        start, stride = self._layout
        inv = self.inverse.reshape(-1, nn, nn)
        # (e, a, c·b + j) for i = 0, a long innermost axis; each component i adds the row stride
        base = (start[inv][..., None] + np.arange(b)).reshape(inv.shape[0], nn, nn * b)
        row_stride = stride[inv[:, :, :1]]  # the same for every block of a block row
        out = np.empty((inv.shape[0], nn, b, nn * b), dtype=np.int64)
        for i in range(b):
            np.add(base, i * row_stride, out=out[:, :, i])
        return out.ravel()

    @cached_property
    def _mirror(self) -> np.ndarray:
        """The block that is each block's transpose."""
        nn = self.nodes_per_element
        inv = self.inverse.reshape(-1, nn, nn)
        mirror = np.empty(self.block_cols.size, dtype=np.int64)
        mirror[inv] = inv.transpose(0, 2, 1)  # an element's block (a, c) meets its block (c, a)
        return mirror

    def _assemble_node_scalar(self, m: np.ndarray) -> sp.csr_matrix:
        """Σ m_e ⊗ I_b in CSR: the scalar sums per node block (in element order, then the mean
        of each block and its mirror), each on the b diagonal components of its block."""
        b, ptr, rows, cols = self.block, self.block_indptr, self.block_rows, self.block_cols
        s = np.bincount(self.inverse, weights=m.ravel(), minlength=cols.size)
        s = 0.5 * (s + s[self._mirror])
        # scalar row (R, i) holds entry (R·b + i, C·b + i) of each block (R, C) of block row R
        first, length = ptr[rows], ptr[rows + 1] - ptr[rows]
        pos = (b * first + np.arange(cols.size) - first)[:, None] + length[:, None] * np.arange(b)
        data, indices = np.empty(cols.size * b), np.empty(cols.size * b, dtype=np.int32)
        data[pos] = s[:, None]
        indices[pos] = cols[:, None] * b + np.arange(b)
        indptr = np.r_[0, np.cumsum(np.repeat(np.diff(ptr), b))]
        n_pad = indptr.size - 1
        a = sp.csr_matrix((data, indices, indptr), shape=(n_pad, n_pad))
        a.has_sorted_indices = True
        a.eliminate_zeros()
        return a[: self.n_dof, : self.n_dof] if n_pad != self.n_dof else a

    def assemble(self, matrices) -> sp.csr_matrix:
        """Sum element matrices (n_elements × nd × nd, DOF order of the pattern's ``dofs``, or a
        :class:`NodeScalar`) into CSR in element order, then symmetrize the sum as (A + Aᵀ)/2
        (removes the round-off asymmetry of the batched products: (i, j) and (j, i) then hold
        the same number); exact zeros are not stored."""
        if isinstance(matrices, NodeScalar):
            if matrices.components == self.block and matrices.values.shape[1] == self.nodes_per_element:
                return self._assemble_node_scalar(matrices.values)
            matrices = matrices.dense()  # DOF runs that do not match the components
        data = np.bincount(self.entry_index, weights=matrices.ravel(), minlength=self.indices.size)
        data += data[self.transpose]
        data *= 0.5
        n_pad = self.indptr.size - 1
        a = sp.csr_matrix((data, self.indices.copy(), self.indptr.copy()), shape=(n_pad, n_pad))
        a.has_sorted_indices = True
        a.eliminate_zeros()
        return a[: self.n_dof, : self.n_dof] if n_pad != self.n_dof else a


_cache: dict = {}  # one entry: the K and M of a mesh share their pattern


def pattern(dofs: np.ndarray, n_dof: int) -> Pattern:
    """The :class:`Pattern` of ``dofs``, reused while the same connectivity is assembled
    (keyed by a digest of its contents, so a new mesh never sees a stale pattern)."""
    dofs = np.ascontiguousarray(dofs)
    key = (n_dof, dofs.shape, dofs.dtype.str, hashlib.blake2b(dofs.data, digest_size=16).digest())
    if key not in _cache:
        _cache.clear()
        _cache[key] = Pattern.of(dofs, n_dof)
    return _cache[key]


def assemble_each(matrix_sets, dofs: np.ndarray, n_dof: int) -> list:
    """Sum each set of element matrices (n_elements × nd × nd or a :class:`NodeScalar`, e.g.
    K's and M's) into one symmetric CSR matrix (n_dof × n_dof) at the global DOF ``dofs``
    (n_elements × nd), one thread per set (numpy and scipy release the GIL in the sums; the
    results do not depend on the schedule)."""
    pat = pattern(dofs, n_dof)
    _ = pat.entry_index, pat.transpose  # computed once, before the threads share them
    with ThreadPoolExecutor(len(matrix_sets)) as pool:
        return list(pool.map(pat.assemble, matrix_sets))
