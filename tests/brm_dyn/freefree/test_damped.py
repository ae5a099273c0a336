"""Damped free-free roots (Eq 24 with modal damping 2ζω on the body modes): the closed form of an
uncoupled system and the undamped roots as ζ → 0 on FE-like sets (the command: tests/brm/cli)."""

import numpy as np

from brm_dyn.freefree.eigen import damped_free_free_roots, free_free_eigen
from brm_dyn.freefree.fe_case import N_RIGID, fe_system


def test_uncoupled_modes_have_the_closed_form_roots():
    """No coupling: each mode is its own oscillator, s = −ζω ± iω√(1 − ζ²); the rigid DOF drop out."""
    w, zeta = np.array([3.0, 7.0, 11.0]), 0.02
    M = np.eye(5)[None].copy()
    M[0, 3:, 3:] = [[5.0, 1.0], [1.0, 4.0]]
    K = np.zeros((1, 5, 5))
    K[0, :3, :3] = np.diag(w**2)
    r = damped_free_free_roots(M, K, 2, [0.0], zeta)
    np.testing.assert_allclose(r.natural_hz[0] * 2 * np.pi, w, rtol=1e-12)
    np.testing.assert_allclose(r.damped_hz[0] * 2 * np.pi, w * np.sqrt(1 - zeta**2), rtol=1e-12)
    np.testing.assert_allclose(r.zeta[0], zeta, rtol=1e-10)


def test_small_damping_keeps_the_undamped_roots(truss_sets, truss_layout):
    alpha = np.radians([0.0, 45.0, 90.0])
    _, M, K, _ = fe_system(truss_sets, truss_layout, alpha)
    undamped = free_free_eigen(M, K, N_RIGID, alpha).frequencies_hz
    nearly = damped_free_free_roots(M, K, N_RIGID, alpha, 1e-7)
    np.testing.assert_allclose(nearly.natural_hz, undamped, rtol=1e-9)
    damped = damped_free_free_roots(M, K, N_RIGID, alpha, 0.005)
    # C = 2ζ K^½ is not a combination of M and K: it couples near-degenerate roots at first order
    # in ζ (measured 1.7e-3 on this truss's closest pair), the isolated ones move at O(ζ²)
    np.testing.assert_allclose(damped.natural_hz, undamped, rtol=2 * 0.005)
    assert np.all(damped.zeta > 0)  # every elastic root decays
