"""free_free_eigen refuses what Eq 24 cannot be: a non-symmetric or non-finite M, a non-finite
K (also from an extreme ω), each with the matrix and the reason; and the residual limit the
report's self-check uses is the one the module states."""

import numpy as np
import pytest

from brm_dyn.errors import FreeFreeInputError
from brm_dyn.freefree.eigen import EIGEN_RESIDUAL_LIMIT, SYMMETRY_RTOL, assemble_free_free, free_free_eigen
from brm_dyn.freefree.thesis_case import thesis_matrices

ALPHA = np.array([0.0, 1.0])


def _thesis():
    M, K = thesis_matrices(ALPHA)
    return M.copy(), K.copy()


def _lower_triangle_changed(M, K):
    M[1, -1, 0] += 1e-6 * np.max(np.abs(M))  # one entry of the lower triangle only


def _nan_in_m(M, K):
    M[0, 2, -2] = M[0, -2, 2] = np.nan


def _inf_in_m(M, K):
    M[1, -1, -1] = np.inf


def _nan_in_k(M, K):
    K[0, 0, 0] = np.nan


def _inf_in_k(M, K):
    K[1, 3, 3] = np.inf


@pytest.mark.parametrize("spoil, key, reason", [
    (_lower_triangle_changed, "M (symmetry)", "max |M − Mᵀ|"),
    (_nan_in_m, "M (values)", "2 NaN/Inf entries, first at (0, 2, 11)"),
    (_inf_in_m, "M (values)", "1 NaN/Inf entries"),
    (_nan_in_k, "K (values)", "first at (0, 0, 0)"),
    (_inf_in_k, "K (values)", "1 NaN/Inf"),
], ids=["non_symmetric_M", "nan_M", "inf_M", "nan_K", "inf_K"])
def test_matrices_outside_eq24_are_refused_with_the_reason(spoil, key, reason):
    M, K = _thesis()
    free_free_eigen(M, K, 3, ALPHA)  # the untouched thesis case solves
    spoil(M, K)
    with pytest.raises(FreeFreeInputError) as info:
        free_free_eigen(M, K, 3, ALPHA)
    assert str(info.value).startswith(key) and reason in str(info.value), str(info.value)


def test_symmetry_within_rounding_is_accepted():
    M, K = _thesis()
    M[1, -1, 0] *= 1.0 + 0.1 * SYMMETRY_RTOL
    assert free_free_eigen(M, K, 3, ALPHA).max_residual.max() < EIGEN_RESIDUAL_LIMIT


@pytest.mark.parametrize("omega", [1e300, 1e200, float("inf")])
def test_extreme_omega_is_refused_not_a_numpy_error(omega):
    with pytest.raises(FreeFreeInputError, match="omega_tau .*0 < ω ≤ 1e\\+100"):
        assemble_free_free([omega], [2.0], np.zeros((1, 3)), np.zeros((1, 3)), np.eye(3))
