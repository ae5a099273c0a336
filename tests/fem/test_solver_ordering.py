"""fem.ordering: the nested-dissection ordering behind the ``superlu-nd`` path of fem.solver."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse import csgraph

from fem import ordering, solver
from fem.attachment import BaseRegion, partition
from fem.body import transmitter
from fem.model import build_model


def _grid(nx, ny):
    """The 5-point pattern of an nx × ny grid (vertex i + nx j)."""
    path = lambda n: sp.diags([1.0, 1.0], [-1, 1], shape=(n, n))
    return sp.kron(sp.identity(ny), path(nx)) + sp.kron(path(ny), sp.identity(nx))


@pytest.mark.parametrize("graph", [
    _grid(1, 1), _grid(5, 1), _grid(30, 20),
    sp.block_diag([_grid(9, 9), sp.csr_matrix((3, 3)), _grid(20, 4)]),  # pieces and isolated vertices
    sp.random(400, 400, density=0.01, random_state=1) + sp.random(400, 400, density=0.01, random_state=1).T,
], ids=["one", "path", "grid", "disconnected", "random"])
def test_is_a_permutation(graph):
    p = ordering.nested_dissection(graph)
    assert np.array_equal(np.sort(p), np.arange(graph.shape[0]))


def test_the_separator_separates_in_balance():
    """On a 60 × 20 grid the separator is a column (20 vertices, the smallest balanced level
    from a corner would be a diagonal) whose removal leaves two sides of ≥ BALANCE each."""
    g = sp.csr_matrix(_grid(60, 20))
    sep = ordering._level_separator(g)
    rest = np.setdiff1d(np.arange(g.shape[0]), sep)
    n_parts, label = csgraph.connected_components(g[rest][:, rest], directed=False)
    sizes = np.bincount(label)
    assert n_parts >= 2 and sizes.min() >= ordering.BALANCE * g.shape[0]
    assert sep.size <= 21


def _fill(a, method):
    """nnz(L + U) of the SuperLU factor of ``a`` by ``method``."""
    if method == "superlu-nd":
        p = solver.fill_ordering(a, method, 3)[1]
        a, spec = solver._symmetric_permutation(sp.csr_matrix(a), p), "NATURAL"
    else:
        a, spec = sp.csc_matrix(a), "MMD_AT_PLUS_A"
    lu = spla.splu(a, permc_spec=spec, diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    return lu.L.nnz + lu.U.nnz


def test_less_fill_than_minimum_degree_on_the_solid():
    """The reason superlu-nd is the plain install's path: on a 6 336-DOF hex20 tube's K_II
    nested dissection of the node graph fills less than SuperLU's minimum degree (3.78e6
    against 4.31e6 nonzeros when measured), and its factor solves K_II."""
    k = partition(build_model(transmitter(), "solid", n_theta=24, n_r=2, n_z=8), BaseRegion()).K_II
    assert _fill(k, "superlu-nd") < 0.95 * _fill(k, "superlu-mmd")
    b = np.random.default_rng(0).standard_normal((k.shape[0], 2))
    x = solver.factorize(k, "superlu-nd", 3).solve(b)
    assert np.linalg.norm(k @ x - b) < 1e-10 * np.linalg.norm(b)
