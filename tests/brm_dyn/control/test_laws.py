"""Eq 8 and Eq 19–21 against closed forms and numeric extrema; the linearized loop (Eq 16/22)."""

import math

import numpy as np
import pytest

from brm_dyn.control.laws import (Controller, ControlInputError, PDLaw, SecondOrderFilter, cascade, critical_gain,
                             lead_lag, lead_lag_max_phase, max_real_pole, nmp_notch, notch,
                             notch_phase_extrema, single_axis_loop)

W = np.logspace(-3, 4, 400001)  # rad/s, dense enough for 1e-6 relative extrema


@pytest.mark.parametrize("wz, wp, zeta", [(2.0, 8.0, 0.3), (14.0, 6.0, 0.5), (1.0, 1.5, 1.0), (20.0, 6.0, 0.2)])
def test_eq20_max_phase_matches_the_numeric_extremum(wz, wp, zeta):
    f = lead_lag(wz, wp, zeta)
    ph = f.phase_rad(W)
    i = np.argmax(ph) if wp > wz else np.argmin(ph)
    phi, wc = lead_lag_max_phase(wz, wp, zeta)
    assert phi == pytest.approx(ph[i], abs=1e-8)
    assert wc == pytest.approx(W[i], rel=2e-4) and wc == pytest.approx(math.sqrt(wz * wp))
    assert math.copysign(1.0, phi) == math.copysign(1.0, wp - wz)


def test_k_infinity_and_notch_depth():
    f = SecondOrderFilter(14.0, 6.0, 1.0, 1.5)  # Figure 20 lag filter
    assert f.k_infinity_db == pytest.approx(40 * math.log10(6 / 14))
    assert f.gain_db(1e7) == pytest.approx(f.k_infinity_db, abs=1e-6)
    assert f.gain_db(1e-7) == pytest.approx(0.0, abs=1e-9)
    for g in (notch(7.0, 0.05, 0.7), nmp_notch(7.0, -0.05, 0.7)):
        assert g.gain_db(7.0) == pytest.approx(20 * math.log10(0.05 / 0.7), abs=1e-10)
        assert np.min(g.gain_db(W)) == pytest.approx(g.gain_db(7.0), abs=1e-6)
        assert g.k_infinity_db == 0.0


@pytest.mark.parametrize("zz, zp", [(0.1, 0.8), (0.02, 1.0), (0.5, 0.7)])
def test_eq21_corrected_matches_numeric_extrema_and_the_printed_form_does_not(zz, zp):
    wc = 5.0
    ph = notch(wc, zz, zp).phase_rad(W)
    w1, w2 = notch_phase_extrema(wc, zz, zp)
    assert w1 == pytest.approx(W[np.argmin(ph)], rel=1e-4)  # maximum lag below ω_c
    assert w2 == pytest.approx(W[np.argmax(ph)], rel=1e-4)  # maximum lead above ω_c
    assert w1 * w2 == pytest.approx(wc**2)
    c = 2 * zz * zp + 1  # Eq 21 as printed (outer root only on the first term)
    printed = wc * (math.sqrt(c) - math.sqrt(c * c - 1)), wc * (math.sqrt(c) + math.sqrt(c * c - 1))
    assert abs(printed[0] - w1) / w1 > 0.02 and abs(printed[1] - w2) / w2 > 0.02


def test_nmp_notch_phase_runs_to_minus_two_pi():
    ph = nmp_notch(7.0, -1e-5, 0.7).phase_rad(W)
    assert np.all(np.diff(ph) <= 1e-12) and ph[-1] == pytest.approx(-2 * np.pi, abs=1e-3)


def test_state_space_realization_and_cascade():
    f, g = SecondOrderFilter(14.0, 6.0, 1.0, 1.5), nmp_notch(7.0, -1e-5, 0.7)
    s = np.array([0.3j, 2.0j, 7.0j, 40.0j, 1.0 + 3.0j])
    np.testing.assert_allclose(f.state_space().transfer(s), f(s), rtol=1e-12)
    np.testing.assert_allclose(cascade([f, g]).transfer(s), f(s) * g(s), rtol=1e-10)
    assert cascade([]).transfer(s) == pytest.approx(np.ones(s.size))
    assert np.all(np.linalg.eigvals(f.state_space().A).real < 0)


def test_pd_law_eq8():
    pd = PDLaw([1.0e4, 2.0e4, 3.0e4], 0.3)
    q = np.array([1e-3, -2e-3, 5e-4, math.sqrt(1 - 5.25e-6)])
    w = np.array([1e-4, 0.0, -2e-4])
    np.testing.assert_allclose(pd.wheel_rate(q, w), pd.gain * (q[:3] * q[3] + 0.3 * w), rtol=1e-15)


def test_rigid_axis_poles_are_the_eq8_second_order_form():
    I, k, tau = 6000.0, 2.0e4, 0.3
    ev = np.linalg.eigvals(single_axis_loop(I, [0.0], [7.0], k, tau))
    rigid = np.sort_complex(ev[np.abs(np.abs(ev) - 7.0) > 1e-6])
    wn = math.sqrt(k / (2 * I))
    zeta = tau * wn
    expected = np.sort_complex(np.array([-zeta * wn + 1j * wn * math.sqrt(1 - zeta**2),
                                         -zeta * wn - 1j * wn * math.sqrt(1 - zeta**2)]))
    np.testing.assert_allclose(rigid, expected, rtol=1e-10)


def test_collocated_pd_never_destabilizes_but_an_nmp_notch_does():
    args = (5949.0, [30.0], [7.0])
    assert all(max_real_pole(single_axis_loop(*args, k, 0.01)) < 0 for k in np.logspace(3, 10, 15))
    filt = (nmp_notch(7.0, -1e-5, 0.7),)
    kc = critical_gain(lambda k: single_axis_loop(*args, k, 0.3, filt), 1e3, 1e8)
    ev = np.linalg.eigvals(single_axis_loop(*args, kc, 0.3, filt))
    crossing = ev[np.argmax(ev.real)]
    assert abs(crossing.real) < 1e-6 and abs(crossing.imag) > 1.0  # a Hopf pair on the axis
    assert max_real_pole(single_axis_loop(*args, 0.9 * kc, 0.3, filt)) < 0
    assert max_real_pole(single_axis_loop(*args, 1.1 * kc, 0.3, filt)) > 0


@pytest.mark.parametrize("make, kwargs", [
    (SecondOrderFilter, dict(omega_z=-1.0, omega_p=1.0, zeta_z=0.1, zeta_p=0.2)),
    (SecondOrderFilter, dict(omega_z=1.0, omega_p=1.0, zeta_z=0.1, zeta_p=0.0)),
    (notch, dict(omega_c=5.0, zeta_z=-0.1, zeta_p=0.7)),
    (nmp_notch, dict(omega_c=5.0, zeta_z=-0.9, zeta_p=0.7)),
    (lead_lag, dict(omega_z=5.0, omega_p=5.0, zeta_z=0.5)),
    (PDLaw, dict(gain=-1.0, time_constant=0.3)),
    (notch_phase_extrema, dict(omega_c=5.0, zeta_z=0.0, zeta_p=1.0)),
])
def test_bad_input_names_the_parameter(make, kwargs):
    with pytest.raises(ControlInputError, match="allowed"):
        make(**kwargs)


def test_loop_rejects_a_nonphysical_coupling():
    with pytest.raises(ControlInputError, match="coupling"):
        single_axis_loop(100.0, [20.0], [7.0], 1e4, 0.3)


COMPENSATORS = {"lead": lead_lag(14.0, 6.0, 1.0, 1.5), "notch": notch(12.0, 0.05, 0.7),
                "nmp notch": nmp_notch(12.0, -1e-5, 1.0)}


@pytest.mark.parametrize("method, scipy_method", [("zoh", "zoh"), ("tustin", "bilinear")])
@pytest.mark.parametrize("name", [*COMPENSATORS, "cascade"])
def test_each_discretized_compensator_is_scipys_cont2discrete(name, method, scipy_method):
    """Issue 22: the ZOH input matrix replaced by B·T went unnoticed; each compensator's discrete
    equivalent (both methods) against scipy.signal.cont2discrete of the same realization."""
    import scipy.signal
    ss = cascade(tuple(COMPENSATORS.values())) if name == "cascade" else COMPENSATORS[name].state_space()
    T = 0.0177
    d = ss.discretized(T, method)
    Ad, Bd, Cd, Dd, _ = scipy.signal.cont2discrete((ss.A, ss.B[:, None], ss.C[None, :], np.array([[ss.D]])), T,
                                                   method=scipy_method)
    for ours, ref in ((d.A, Ad), (d.B, Bd[:, 0]), (d.C, Cd[0]), (d.D, Dd[0, 0])):
        np.testing.assert_allclose(ours, ref, rtol=1e-12, atol=1e-14 * np.abs(ref).max())


def test_the_controller_runs_the_discretization_it_names():
    ctrl = Controller.thesis(1e5, (COMPENSATORS["notch"],), sample_period_s=0.02, discretization="tustin")
    tustin = cascade((COMPENSATORS["notch"],)).tustin(0.02)
    np.testing.assert_allclose(ctrl.block().A[:2, :2], tustin.A, rtol=1e-14)  # axis t1's two filter states
    with pytest.raises(ControlInputError, match="discretization"):
        Controller.thesis(1e5, discretization="euler")
