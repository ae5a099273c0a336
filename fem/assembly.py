"""Global sparse assembly of batched element matrices (no Python loop over elements).

Global DOF numbering: node-major, ``dof = node * dofs_per_node + local``; with 6 DOF per node
the local order is (tx, ty, tz, rx, ry, rz), with 3 it is (tx, ty, tz).

Assembly works on node blocks (dofs_per_node × dofs_per_node): the block sparsity pattern and
the map from element blocks to it are computed once per connectivity (:class:`Pattern`, one
sort of the node pairs: 9–36× fewer keys than scalar entries) and reused for every matrix on
the same mesh (K and M); the sum is one ``bincount`` pass in element order (deterministic) over
the symmetrized element matrices, so entries (i, j) and (j, i) add the same numbers in the same
order and the result is exactly symmetric.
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
class Pattern:
    """The block sparsity pattern of one connectivity and the map from element blocks to it.

    ``inverse``: global block of each element node-pair block (element-major order);
    ``indptr``/``indices``: block CSR pattern (sorted)."""

    n_dof: int
    block: int
    nodes_per_element: int
    inverse: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray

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
        return cls(n_dof, b, nodes.shape[1], inverse, indptr, cols)

    @cached_property
    def entry_index(self) -> np.ndarray:
        """Position in the block data array (n_blocks, b, b) of every element-matrix entry
        (n_elements, nn·b, nn·b), flattened in the element matrices' memory order."""
        b, nn = self.block, self.nodes_per_element
        inv = self.inverse.reshape(-1, nn, 1, nn, 1) * (b * b)
        i, j = np.arange(b).reshape(b, 1, 1) * b, np.arange(b)  # component (i, j) of each block
        return (inv + i + j).ravel()

    def assemble(self, matrices: np.ndarray) -> sp.csr_matrix:
        """Sum element matrices (n_elements × nd × nd, DOF order of the pattern's ``dofs``)
        into CSR after symmetrizing each as (Ke + Keᵀ)/2 (removes the round-off asymmetry of the
        batched products); exact zeros are not stored."""
        b = self.block
        sym = 0.5 * (matrices + matrices.transpose(0, 2, 1))
        n_blocks = self.indices.size
        data = np.bincount(self.entry_index, weights=sym.ravel(), minlength=n_blocks * b * b)
        n_pad = (len(self.indptr) - 1) * b
        a = sp.bsr_matrix((data.reshape(n_blocks, b, b), self.indices, self.indptr), shape=(n_pad, n_pad)).tocsr()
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
    """Sum each set of element matrices (n_elements × nd × nd, e.g. K's and M's) into one
    symmetric CSR matrix (n_dof × n_dof) at the global DOF ``dofs`` (n_elements × nd), one
    thread per set: numpy and scipy release the GIL in the sums (K and M of the 90 240-DOF
    hex20: 0.50 s against 0.80 s one after the other; results identical)."""
    pat = pattern(dofs, n_dof)
    _ = pat.entry_index  # computed once, before the threads share it
    with ThreadPoolExecutor(len(matrix_sets)) as pool:
        return list(pool.map(pat.assemble, matrix_sets))
