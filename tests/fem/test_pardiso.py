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

