"""Global assembly (fem.assembly) against a second, plain implementation: the element matrices
of each family summed entry by entry through scipy's COO → CSR (duplicates added), each
symmetrized first."""

import numpy as np
import pytest
import scipy.sparse as sp

from fem.assembly import NodeScalar, Pattern, assemble_each, element_dofs
from fem.body import transmitter
from fem.model import build_mesh, element_family

BODY = transmitter()


def coo_sum(matrices: np.ndarray, dofs: np.ndarray, n_dof: int) -> sp.csr_matrix:
    """Σ_e (Ke + Keᵀ)/2 scattered at dofs[e] × dofs[e], by COO."""
    if isinstance(matrices, NodeScalar):
        matrices = matrices.dense()
    sym = 0.5 * (matrices + matrices.transpose(0, 2, 1))
    rows = np.repeat(dofs, dofs.shape[1], axis=1).ravel()
    cols = np.tile(dofs, (1, dofs.shape[1])).ravel()
    return sp.coo_matrix((sym.ravel(), (rows, cols)), shape=(n_dof, n_dof)).tocsr()


@pytest.mark.parametrize("family", ["beam", "shell", "solid"])
def test_assembly_equals_the_plain_coo_sum_and_is_exactly_symmetric(family):
    mesh = build_mesh(BODY, family, "coarse")
    fam = element_family(family)
    ke, me = fam.element_matrices(mesh, BODY)
    dofs = element_dofs(mesh.cells, fam.dofs_per_node)
    n_dof = mesh.n_nodes * fam.dofs_per_node
    for got, element in zip(assemble_each((ke, me), dofs, n_dof), (ke, me)):
        ref = coo_sum(element, dofs, n_dof)
        assert isinstance(got, sp.csr_matrix) and got.shape == (n_dof, n_dof) and got.has_sorted_indices
        scale = abs(ref).max()
        # to round-off everywhere (an entry whose terms cancel is 0 in one sum and round-off in the other)
        assert abs(got - ref).max() <= 1e-15 * scale
        assert (got != got.T).nnz == 0  # exactly symmetric
        assert np.all(got.data != 0.0)  # no stored zeros


def test_pattern_maps_and_a_dof_count_that_pads_the_last_block():
    # two 2-node elements with 3 DOF per node, on 3 nodes, and one DOF more than the nodes hold
    dofs = element_dofs(np.array([[0, 1], [1, 2]]), 3)
    rng = np.random.default_rng(0)
    ke = rng.standard_normal((2, 6, 6))
    pat = Pattern.of(dofs, 10)
    assert pat.block == 3 and pat.indptr.size - 1 == 12  # padded to whole blocks of 3
    positions = np.arange(pat.indices.size)
    assert np.array_equal(pat.transpose[pat.transpose], positions)
    a = pat.assemble(ke)
    assert a.shape == (10, 10)
    assert np.allclose(a.toarray(), coo_sum(ke, dofs, 10).toarray(), rtol=0, atol=1e-15 * np.abs(ke).max())


def test_node_scalar_is_its_dense_expansion_and_falls_back_where_the_blocks_differ():
    rng = np.random.default_rng(1)
    m = rng.standard_normal((2, 2, 2))
    m = m + m.transpose(0, 2, 1)
    expanded = NodeScalar(m, 3).dense()
    assert expanded.shape == (2, 6, 6) and expanded[1, 3 + 2, 0 + 2] == m[1, 1, 0] and expanded[1, 3, 1] == 0.0
    dofs = element_dofs(np.array([[0, 1], [1, 2]]), 3)
    pat = Pattern.of(dofs, 9)
    assert np.array_equal(pat.assemble(NodeScalar(m, 3)).toarray(), pat.assemble(expanded).toarray())
    # components that are not the pattern's block size: assembled from the dense expansion
    per_dof = NodeScalar(np.repeat(np.repeat(m, 3, axis=1), 3, axis=2), 1)
    assert np.allclose(pat.assemble(per_dof).toarray(), coo_sum(per_dof, dofs, 9).toarray(), rtol=0, atol=1e-15)
