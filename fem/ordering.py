"""Nested-dissection fill-reducing ordering of a sparse symmetric pattern, with scipy alone (for
the SuperLU path, where neither METIS nor CHOLMOD is installed).

Automatic nested dissection by level structures (George & Liu, SIAM J. Numer. Anal. 15 (1978)
1053): from a pseudo-peripheral vertex (the far end of repeated breadth-first searches), the
breadth-first levels of a connected piece; of the levels that leave at least ``BALANCE`` of the
piece on either side, the smallest one; its vertices adjacent to the next level separate the
piece (a breadth-first edge joins adjacent levels only). The two sides are ordered first, each
the same way, the separator last; a piece of at most ``LEAF`` vertices keeps its natural order.
On the hex20 tube this finds the cross-section rings and, below them, their arcs: the ordering
of a long thin body that minimum degree misses (docs/MEASUREMENTS.md).
"""

import numpy as np
import scipy.sparse as sp
from scipy.sparse import csgraph

# Pieces of at most LEAF vertices are not dissected further; a separating level must leave at
# least BALANCE of its piece on each side (both chosen on the hex20 tube's fill).
LEAF = 16
BALANCE = 0.2


def nested_dissection(graph: sp.spmatrix) -> np.ndarray:
    """The elimination order of the vertices of the symmetric pattern ``graph`` (n × n, values
    and diagonal ignored): a permutation p of 0..n−1, vertex p[0] eliminated first."""
    g = sp.csr_matrix(graph, copy=True)
    g.setdiag(0)
    g.eliminate_zeros()
    g.data[:] = 1.0
    order = []
    # explicit stack: ("cut", piece) dissects a piece, ("emit", vertices) appends them; a piece's
    # separator is pushed before its sides so that it is emitted after them
    stack = [("cut", np.arange(g.shape[0]))]
    while stack:
        what, idx = stack.pop()
        if what == "emit" or idx.size <= LEAF:
            order.append(idx)
            continue
        sub = g[idx][:, idx]
        n_parts, label = csgraph.connected_components(sub, directed=False)
        if n_parts > 1:
            stack.extend(("cut", idx[label == c]) for c in range(n_parts))
            continue
        sep = _level_separator(sub)
        if sep is None:
            order.append(idx)
            continue
        rest = np.ones(idx.size, dtype=bool)
        rest[sep] = False
        stack.append(("emit", idx[sep]))
        stack.append(("cut", idx[rest]))  # its components are split at the next pop
    return np.concatenate(order)


def _level_separator(sub: sp.csr_matrix) -> np.ndarray | None:
    """Local indices of a separator of the connected pattern ``sub`` (module docstring), or
    None where the breadth-first structure has fewer than three levels."""
    def levels(v):
        return csgraph.shortest_path(sub, unweighted=True, indices=v, directed=False).astype(int)

    level = levels(0)
    for _ in range(3):  # a pseudo-peripheral start: the far end, while the eccentricity grows
        further = levels(int(np.argmax(level)))
        if further.max() <= level.max():
            break
        level = further
    depth = level.max()
    if depth < 2:
        return None
    counts = np.bincount(level)
    below = np.cumsum(counts) - counts  # vertices on levels < l
    above = sub.shape[0] - below - counts
    inner = np.arange(1, depth)
    balanced = np.minimum(below[inner], above[inner]) >= BALANCE * sub.shape[0]
    if balanced.any():
        cut = inner[balanced][np.argmin(counts[inner][balanced])]
    else:
        cut = int(np.clip(np.searchsorted(np.cumsum(counts), sub.shape[0] / 2), 1, depth - 1))
    on_level = np.flatnonzero(level == cut)
    touches_next = sub[on_level] @ (level == cut + 1).astype(float) > 0
    return on_level[touches_next]
