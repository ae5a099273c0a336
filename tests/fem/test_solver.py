"""The factorization paths of the cantilever solve agree (CHOLMOD where installed, SuperLU
with the symmetric minimum-degree ordering, SuperLU's default ordering, dense LAPACK)."""

import numpy as np
import pytest

from fem import solver
from fem.attachment import BaseRegion, partition
from fem.body import transmitter
from fem.model import build_model

METHODS = ["superlu-mmd", "superlu-colamd"] + (["cholmod"] if solver._cholmod is not None else [])


@pytest.fixture(scope="module")
def blocks():
    p = partition(build_model(transmitter(), "shell", "coarse"), BaseRegion())
    return p.K_II, p.M_II


@pytest.fixture(scope="module")
def dense(blocks):
    return solver.lowest_modes(*blocks, 8, dense=True)


@pytest.mark.parametrize("method", METHODS)
def test_methods_agree_with_dense(blocks, dense, method):
    k, m = blocks
    lam, phi = solver.lowest_modes(k, m, 8, factor=solver.factorize(k, method))
    assert np.allclose(lam, dense[0], rtol=1e-10)
    assert np.allclose(phi.T @ (m @ phi), np.eye(8), atol=1e-10)
    x = np.linspace(0.0, 1.0, k.shape[0])
    assert np.allclose(k @ solver.factorize(k, method).solve(x), x, rtol=1e-8, atol=1e-10 * np.abs(x).max())


def test_repeatable(blocks):
    a = solver.lowest_modes(*blocks, 6)
    b = solver.lowest_modes(*blocks, 6)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_unknown_method(blocks):
    with pytest.raises(ValueError, match="factorization method"):
        solver.factorize(blocks[0], "magic")
