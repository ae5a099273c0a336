"""Global sparse assembly of batched element matrices (no Python loop over elements).

Global DOF numbering: node-major, ``dof = node * dofs_per_node + local``; with 6 DOF per node
the local order is (tx, ty, tz, rx, ry, rz), with 3 it is (tx, ty, tz).
"""

import numpy as np
import scipy.sparse as sp


def element_dofs(cells: np.ndarray, dofs_per_node: int) -> np.ndarray:
    """Global DOF indices (n_elements × nodes_per_element·dofs_per_node), node-major."""
    return (cells[:, :, None] * dofs_per_node + np.arange(dofs_per_node)).reshape(cells.shape[0], -1)


def assemble(matrices: np.ndarray, dofs: np.ndarray, n_dof: int) -> sp.csr_matrix:
    """Sum the element matrices (n_elements × nd × nd) into one CSR matrix: one COO → CSR.

    The result is symmetrized as (A + Aᵀ)/2 to remove round-off asymmetry of the batched products."""
    rows = np.broadcast_to(dofs[:, :, None], matrices.shape).ravel()
    cols = np.broadcast_to(dofs[:, None, :], matrices.shape).ravel()
    a = sp.coo_matrix((matrices.ravel(), (rows, cols)), shape=(n_dof, n_dof)).tocsr()
    a.sum_duplicates()
    return ((a + a.T) * 0.5).tocsr()
