"""Eq 24–25 solver: both methods, indefinite M, flags, input errors."""

import numpy as np
import pytest
import scipy.linalg

from brm_dyn.errors import FreeFreeInputError
from brm_dyn.freefree.fe_case import fe_system
from brm_dyn.freefree.eigen import assemble_free_free, default_alpha_grid, free_free_eigen
from brm_dyn.freefree.thesis_case import thesis_matrices

ALPHA = np.array([0.0, 0.8, 2.0, np.pi])


def test_default_grid():
    a = default_alpha_grid()
    assert a.shape == (181,) and a[0] == 0.0 and a[-1] == np.pi
    np.testing.assert_allclose(np.diff(a), np.pi / 180)
    assert default_alpha_grid(7).shape == (7,) and default_alpha_grid(7)[-1] == np.pi


def test_cholesky_and_condensed_agree_on_spd(truss_sets, truss_layout):
    _, M, K, _ = fe_system(truss_sets, truss_layout, ALPHA, n_modes=8)
    chol = free_free_eigen(M, K, 6, ALPHA, method="cholesky")
    cond = free_free_eigen(M, K, 6, ALPHA)
    np.testing.assert_allclose(chol.min_m_eigenvalue, np.linalg.eigvalsh(M)[:, 0], rtol=1e-10)
    assert chol.m_positive_definite.all() and chol.rigid_ok.all()
    np.testing.assert_allclose(chol.eigenvalues, cond.eigenvalues, rtol=1e-9)
    fast = free_free_eigen(M, K, 6, ALPHA, modes=False)
    np.testing.assert_allclose(fast.eigenvalues, cond.eigenvalues, rtol=1e-12)
    assert fast.modes is None and fast.max_residual is None
    assert np.abs(chol.rigid_eigenvalues).max() < 1e-8 * chol.eigenvalues.max()
    assert chol.max_residual.max() < 1e-11 and cond.max_residual.max() < 1e-11
    # modes are M-orthonormal
    X = chol.modes
    G = np.swapaxes(X, 1, 2) @ M @ X
    np.testing.assert_allclose(G, np.broadcast_to(np.eye(G.shape[-1]), G.shape), atol=1e-9)


def test_indefinite_m_gives_flagged_imaginary_roots_matching_scipy_eig():
    M, K = thesis_matrices(ALPHA)
    res = free_free_eigen(M, K, 3, ALPHA)
    assert not res.m_positive_definite.any()
    assert (res.n_negative_m_eigenvalues == 3).all() and (res.min_m_eigenvalue < -1e3).all()
    full = np.linalg.eigvalsh(M)  # the QR-reduced spectrum against the full one
    np.testing.assert_array_equal(res.n_negative_m_eigenvalues, (full < 0).sum(axis=1))
    np.testing.assert_allclose(res.min_m_eigenvalue, full[:, 0], rtol=1e-10)
    assert (res.method == "condensed").all() and (res.n_unstable == 3).all()
    om = res.omega_rad_s
    assert np.all(np.isfinite(om)) and np.all(np.abs(om) > 1e-3)
    np.testing.assert_array_equal(om[res.unstable].real, 0.0)
    assert np.all(om[res.unstable].imag > 0) and np.all(om[~res.unstable].imag == 0)
    for i in range(ALPHA.size):  # independent: the general (QZ) pencil solver
        lam = np.sort(scipy.linalg.eigvals(K[i], M[i]).real)
        np.testing.assert_allclose(np.sort(np.r_[res.eigenvalues[i], 0, 0, 0]), lam, atol=1e-8, rtol=1e-8)
    assert res.max_residual.max() < 1e-12
    with pytest.raises(FreeFreeInputError, match="method"):
        free_free_eigen(M, K, 3, ALPHA, method="cholesky")
    with pytest.raises(FreeFreeInputError, match="unstable"):
        res.real_omega_rad_s()


@pytest.mark.parametrize("call, key", [
    (lambda: assemble_free_free([1.0, 0.0], [2.0], np.zeros((2, 3)), np.zeros((1, 3)), np.eye(3)), "omega_tau"),
    (lambda: assemble_free_free([1.0], [2.0], np.zeros((2, 3)), np.zeros((1, 3)), np.eye(3)), "M_AEO_tau"),
    (lambda: assemble_free_free([1.0], [2.0], np.zeros((1, 3)), np.zeros((1, 3)), np.ones((3, 2))), "M_ARO"),
    (lambda: free_free_eigen(np.eye(5)[None], np.eye(5)[None], 2, [0.0]), "K"),
    (lambda: free_free_eigen(2 * np.eye(5)[None], np.diag([1.0, 1, 1, 0, 0])[None], 2, [0.0]), "unit modal mass"),
    (lambda: free_free_eigen(np.eye(5)[None], np.zeros((1, 5, 5)), 5, [0.0]), "n_rigid"),
    (lambda: free_free_eigen(np.eye(5)[None], np.zeros((1, 5, 5)), 2, [0.0, 1.0]), "alpha"),
    (lambda: free_free_eigen(np.eye(5)[None], np.zeros((1, 5, 5)), 2, [0.0], method="qz"), "method"),
])
def test_bad_inputs_name_the_parameter(call, key):
    with pytest.raises(FreeFreeInputError, match=key):
        call()
