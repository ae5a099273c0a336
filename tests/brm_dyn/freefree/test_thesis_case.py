"""Figure 17 from the thesis inputs (13 × 13, Eq 24–25); targets, not outputs."""

import numpy as np
import pytest

from brm_dyn.spacecraft.inertia import spacecraft_inertia
from brm_dyn.spacecraft.layout import load_layout
from brm_dyn.freefree.thesis_case import figure11_rigid_bodies, thesis_free_free, thesis_sensitivity
from brm_kernel.thesis import (FIGURE14_M_AEO, FIGURE17_SINGLE_BODY_RAD_S, FIGURE17_WITH_COUPLING_RAD_S,
                               FIGURE17_ZERO_ROWS)


@pytest.fixture(scope="module")
def coupled():
    return thesis_free_free()


def test_with_coupling_seven_real_and_three_imaginary(coupled):
    assert coupled.omega_rad_s.shape == (181, 10) and coupled.n_rigid == 3
    assert (coupled.n_unstable == FIGURE17_ZERO_ROWS).all()
    real = coupled.omega_rad_s[~coupled.unstable].real.reshape(181, 7)
    np.testing.assert_allclose(real, np.broadcast_to(FIGURE17_WITH_COUPLING_RAD_S, real.shape), atol=2e-3)
    assert (coupled.rigid_eigenvalues == 0).all() and coupled.rigid_ok.all()


def test_without_coupling_gives_the_single_body_values():
    res = thesis_free_free([0.0, 1.0, np.pi], with_coupling=False)
    single = np.sort(np.concatenate([FIGURE17_SINGLE_BODY_RAD_S[b] for b in ("transmitter", "receiver")]))
    assert res.m_positive_definite.all() and not res.unstable.any()
    np.testing.assert_allclose(res.real_omega_rad_s(), np.broadcast_to(single, (3, 10)), rtol=1e-12)


def test_why_indefinite_effective_modal_inertia_dwarfs_the_spacecraft_inertia(coupled):
    I_S = spacecraft_inertia(load_layout(), figure11_rigid_bodies(), [0.0]).I_S[0]
    effective = 2 * FIGURE14_M_AEO.T @ FIGURE14_M_AEO
    assert 5e7 < np.trace(effective) < 5e8
    assert np.linalg.eigvalsh(effective)[0] > 1e3 * np.linalg.eigvalsh(I_S)[-1]
    assert (coupled.n_negative_m_eigenvalues == 3).all()


def test_seven_values_hardly_depend_on_the_rigid_inertia():
    sens = thesis_sensitivity()
    assert sens.real_roots_rad_s.shape == (6, 7)
    assert sens.max_change_rad_s < 3e-3
    # the imaginary roots, by contrast, scale with √(I_S)
    ratio = sens.imaginary_roots_rad_s[2] / sens.imaginary_roots_rad_s[1]
    np.testing.assert_allclose(ratio, 10.0, rtol=0.05)
    assert "max change" in sens.report()
