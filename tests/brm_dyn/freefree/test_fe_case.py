"""FE case with FE-like truss modal sets (conftest): limits, full-model cross-check."""

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from brm_dyn.errors import FreeFreeInputError
from brm_dyn.freefree.fe_case import fe_free_free, fe_system
from brm_dyn.spacecraft.transforms import body_transformation

ALPHA = np.array([0.0, 1.1, np.pi])


def test_zero_coupling_gives_the_cantilever_frequencies(truss_sets, truss_layout):
    uncoupled = {b: dataclasses.replace(s, M_AE=np.zeros_like(s.M_AE)) for b, s in truss_sets.items()}
    res = fe_free_free(uncoupled, truss_layout, ALPHA)
    cant = np.sort(np.concatenate([s.omega_rad_s for s in truss_sets.values()]))
    np.testing.assert_allclose(res.real_omega_rad_s(), np.broadcast_to(cant, (3, cant.size)), rtol=1e-10)


def test_physical_coupling_spd_real_six_rigid(truss_sets, truss_layout):
    res = fe_free_free(truss_sets, truss_layout, n_modes=10)
    assert res.alpha_rad.shape == (181,) and res.n_rigid == 6
    assert res.m_positive_definite.all() and not res.unstable.any() and res.rigid_ok.all()
    assert res.rigid_modes.shape == (181, 26, 6)
    assert np.abs(res.rigid_eigenvalues).max() < 1e-8 * res.eigenvalues.max()
    # coupling stiffens nothing and adds mass: each free-free root lies above its cantilever one
    cant = np.sort(np.concatenate([s.omega_rad_s[:10] for s in truss_sets.values()]))
    assert np.all(res.real_omega_rad_s() >= cant * (1 - 1e-12))


def test_all_modes_reproduce_the_full_two_body_model(trusses, truss_sets, truss_layout):
    """Craig–Bampton with every mode is exact: Eq 24 equals the full truss pair with both
    attachment points slaved to {B} at B* by U_A = T U (Eq 15)."""
    res = fe_free_free(truss_sets, truss_layout, ALPHA)
    for i, a in enumerate(ALPHA):
        Ms, Ks = [], []
        for body, t in trusses.items():
            P = scipy.linalg.block_diag(np.eye(t.n_interior), body_transformation(truss_layout, body, [a])[0])
            Ms.append(P.T @ t.M_full @ P)
            Ks.append(P.T @ t.K_full @ P)
        n_t = trusses["transmitter"].n_interior
        n = n_t + trusses["receiver"].n_interior + 6
        M, K = np.zeros((n, n)), np.zeros((n, n))
        idx = [np.r_[np.arange(n_t), n - 6 + np.arange(6)], np.r_[n_t + np.arange(n - 6 - n_t), n - 6 + np.arange(6)]]
        for j in range(2):
            M[np.ix_(idx[j], idx[j])] += Ms[j]
            K[np.ix_(idx[j], idx[j])] += Ks[j]
        lam = scipy.linalg.eigh(K, M, eigvals_only=True)
        assert np.abs(lam[:6]).max() < 1e-8 * lam[-1]
        np.testing.assert_allclose(res.eigenvalues[i], lam[6:], rtol=1e-9)


def test_inputs_checked(truss_sets, truss_layout):
    with pytest.raises(FreeFreeInputError, match="n_modes"):
        fe_system(truss_sets, truss_layout, [0.0], n_modes=100)
    moved = dataclasses.replace(truss_layout, receiver=dataclasses.replace(
        truss_layout.receiver, attachment_m=np.array([0.0, 0.0, 0.1])))
    with pytest.raises(FreeFreeInputError, match="receiver.attachment_m"):
        fe_system(truss_sets, moved, [0.0])
    with pytest.raises(FreeFreeInputError, match="sets"):
        fe_system({"transmitter": truss_sets["transmitter"]}, truss_layout, [0.0])
