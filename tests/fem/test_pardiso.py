"""The MKL PARDISO binding (fem.pardiso): orderings, factor, refusal of a non-SPD matrix."""

import numpy as np
import pytest
import scipy.sparse as sp

from fem import pardiso
from fem.errors import SolverError

pytestmark = pytest.mark.skipif(not pardiso.available(), reason="MKL (libmkl_rt) not installed")


def laplacian(n: int) -> sp.csr_matrix:
    """The SPD 2-D five-point Laplacian on an n × n grid."""
    t = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n))
    return (sp.kron(sp.eye(n), t) + sp.kron(t, sp.eye(n))).tocsr()


def test_nested_dissection_is_a_permutation_that_cuts_fill():
    a = laplacian(40)
    perm = pardiso.nested_dissection(a)
    assert np.array_equal(np.sort(perm), np.arange(a.shape[0]))
    natural = pardiso.PardisoCholesky(a, np.arange(a.shape[0]))
    ordered = pardiso.PardisoCholesky(a, perm)
    assert ordered.nnz_factor < 0.5 * natural.nnz_factor


def test_factor_solves_and_reads_only_the_upper_triangle():
    a = laplacian(30)
    b = np.random.default_rng(0).standard_normal((a.shape[0], 4))
    x = pardiso.PardisoCholesky(sp.triu(a, format="csr")).solve(b)
    assert np.linalg.norm(a @ x - b) / np.linalg.norm(b) < 1e-12
    x1 = pardiso.PardisoCholesky(a).solve(b[:, 0])
    # one right-hand side against four: MKL's threaded solve may differ in the last bits, so the scale
    # is the solution's, not each entry's (an entry near zero has no 12 digits to agree on)
    assert x1.shape == (a.shape[0],) and np.allclose(x1, x[:, 0], rtol=0, atol=1e-12 * np.abs(x).max())


def test_not_positive_definite_is_refused_with_the_reason():
    a = laplacian(10) - 10.0 * sp.eye(100)
    with pytest.raises(SolverError, match="PARDISO phase 12 failed: error -4 .*not positive definite"):
        pardiso.PardisoCholesky(a)


def test_repeatable_bit_for_bit():
    a = laplacian(50)
    b = np.random.default_rng(1).standard_normal((a.shape[0], 6))
    assert np.array_equal(pardiso.PardisoCholesky(a).solve(b), pardiso.PardisoCholesky(a).solve(b))



def node_blocks(n: int) -> sp.csr_matrix:
    """An SPD matrix of 3 × 3 node blocks (node-major DOF): the grid Laplacian ⊗ a full SPD 3 × 3,
    plus the identity."""
    c = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, -0.7], [0.5, -0.7, 2.0]])
    return (sp.kron(laplacian(n), c) + sp.eye(3 * n * n)).tocsr()


def test_block_factor_orders_the_node_graph_and_solves_like_the_scalar_one():
    a = node_blocks(20)
    b = np.random.default_rng(2).standard_normal((a.shape[0], 5))
    blocked = pardiso.PardisoCholesky(a, block=3)
    assert blocked._h.iparm[36] == 3
    # its own ordering is METIS's of the node graph (fill_ordering's for PARDISO)
    assert np.array_equal(blocked._h.perm, pardiso.nested_dissection(laplacian(20)))
    x = blocked.solve(b)
    assert np.linalg.norm(a @ x - b) / np.linalg.norm(b) < 1e-12
    assert np.allclose(blocked.backward(blocked.forward(b)), x, rtol=0, atol=1e-12 * np.abs(x).max())
    scalar = pardiso.PardisoCholesky(a)
    assert np.allclose(scalar.solve(b), x, rtol=0, atol=1e-12 * np.abs(x).max())
    # reads only the upper triangle of the blocks on the diagonal too
    upper = pardiso.PardisoCholesky(sp.triu(a, format="csr"), block=3).solve(b)
    assert np.allclose(upper, x, rtol=0, atol=1e-12 * np.abs(x).max())


def test_block_factor_takes_an_expanded_node_ordering_and_refuses_a_split_node():
    a = node_blocks(12)
    nodes = pardiso.nested_dissection(laplacian(12))
    expanded = (nodes[:, None] * 3 + np.arange(3)).ravel()
    f = pardiso.PardisoCholesky(a, expanded, block=3)
    assert f._h.iparm[36] == 3 and np.array_equal(f._h.perm, nodes)
    split = expanded.copy()
    split[[0, 1]] = split[[1, 0]]  # two DOF of one node swapped: no longer a node ordering
    g = pardiso.PardisoCholesky(a, split, block=3)
    assert g._h.iparm[36] == 0 and np.array_equal(g._h.perm, split)
    b = np.random.default_rng(3).standard_normal(a.shape[0])
    assert np.allclose(f.solve(b), g.solve(b), rtol=0, atol=1e-12 * np.abs(f.solve(b)).max())
    # a size that is not whole blocks: the scalar factorization, with or without an ordering
    odd = laplacian(7)  # 49 rows
    assert pardiso.PardisoCholesky(odd, block=3)._h.iparm[36] == 0
    assert pardiso.PardisoCholesky(odd, np.arange(49), block=3)._h.iparm[36] == 0


@pytest.mark.parametrize("block", [1, 3])
def test_single_precision_factor_solves_to_single_accuracy_and_refines_to_double(block):
    a = node_blocks(20)
    b = np.random.default_rng(4).standard_normal((a.shape[0], 3))
    single = pardiso.PardisoCholesky(a, block=block, single=True)
    double = pardiso.PardisoCholesky(a, block=block)
    assert single._h.iparm[27] == 1 and single._h._data.dtype == np.float32
    assert single.nnz_factor == double.nnz_factor  # the same ordering and fill, in half the bytes
    x = single.solve(b)
    assert x.dtype == np.float64
    residual = np.linalg.norm(a @ x - b) / np.linalg.norm(b)
    assert 1e-10 < residual < 1e-5  # single-precision accuracy: not the double factor's ~1e-15
    assert np.allclose(single.backward(single.forward(b)), x, rtol=0, atol=1e-6 * np.abs(x).max())
    for _ in range(3):  # iterative refinement in double against a: each step gains the single factor's digits
        x += single.solve(b - a @ x)
    assert np.linalg.norm(a @ x - b) / np.linalg.norm(b) < 1e-13
