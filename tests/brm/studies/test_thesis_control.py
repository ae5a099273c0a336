"""The thesis-faithful runs against Figure 18 and closed forms that catch a wrong sign or term:
the quasi-static tracking lag (rate-error sign), exact feedforward tracking (the gyroscopic
term), the Eq 10 command as printed, and the sampled-data threshold hypothesis."""

import numpy as np
import pytest

from brm_dyn.control.laws import Controller, Feedforward
from brm_dyn.plant import thesis_plant
from brm_dyn.simulation.scenario import THESIS_PROFILE, CommandProfile, InitialState
from brm_dyn.simulation.engagement import simulate
from brm.studies.thesis_control import within_printed_rounding
from brm_kernel.thesis import FIGURE18_N_STABLE, THESIS_AXIS_INSTABILITY_GAINS


def test_printed_rounding():
    assert within_printed_rounding(1.93e-8, 2e-8) and within_printed_rounding(5.49e-10, 5e-10)
    assert not within_printed_rounding(5.6e-9, 5e-9) and not within_printed_rounding(1.4e-7, 0.0)


@pytest.fixture(scope="module")
def figure18(thesis_control_study):
    """figure18_rows() on the preset, as the shared control study computed it."""
    return thesis_control_study.figure18


def test_figure18_rate_column_of_the_well_damped_gains_is_reproduced(figure18):
    """K ≥ 1.28e6 (ζ = τ ω_n ≥ 0.1): the rate error is the tracking lag, and rounds to the
    thesis's printed digit; the lightly damped low gains agree within a factor 2."""
    assert len(figure18) == FIGURE18_N_STABLE
    for row in figure18:
        if row.gain >= 1.28e6:
            assert row.rate_within_rounding, row
        else:
            assert 0.5 < row.rate_rad_s / row.thesis_rate_rad_s < 2.0, row


def test_figure18_angle_column_is_the_t2_pointing_angle(figure18):
    """Its low-gain rows are the t2-axis pointing angle (not the full angle, ~3× larger); its
    zeros at K ≥ 2.048e7 are below arccos's resolution."""
    by_gain = {r.gain: r for r in figure18}
    for k in (5e3, 8e4, 2.048e7, 5.03e7):
        assert by_gain[k].angle_within_rounding, by_gain[k]
    assert all(r.angle_rad > 2.5 * r.t2_pointing_rad for r in figure18)


def test_rate_error_is_the_quasi_static_tracking_lag():
    """Eq 8 without feedforward on a rigid axis: I ë + kτ ė + (k/2) e = −I ω̇_c, so at high gain
    ω_c − ω = +2 I ω̈_c / k (t2, where Eq 10's command is largest)."""
    plant, k = thesis_plant(0.0), 5.03e7
    r = simulate(plant, Controller.thesis(k), THESIS_PROFILE, 20.0, InitialState(), n_output=201, rtol=1e-10)
    p = THESIS_PROFILE
    jerk = p.rate_amplitudes[1] * p.rate_frequencies[1] * np.cos(p.rate_frequencies[1] * r.t[-1])
    lag = 2.0 * plant.inertia(r.y[-1, r.layout.alpha])[0][1, 1] * jerk / k
    assert r.rate_error_rad_s[-1, 1] == pytest.approx(lag, rel=0.03)


@pytest.mark.parametrize("feedforward, gimbal", [(Feedforward.FULL, 0.05), (Feedforward.TRANSMITTER, 0.0)])
def test_eq5_feedforward_tracks_a_fast_slew_exactly_on_a_rigid_plant(feedforward, gimbal):
    """With the commanded motion's own torque fed forward, a rigid spacecraft starting on the
    command stays on it; a low gain makes any missing term show as ≥ 1e-5 rad. The wheels start
    with momentum: with zero total H the gyroscopic term ω_c × (I_S ω_c + h_W) = ω_c × H would
    vanish on the command, here it is ~0.2 N·m."""
    slew = CommandProfile((1e-3, 2e-3, -1e-3), (0.5, 0.7, 0.3), gimbal, 1.0)
    spun = InitialState(wheel_momentum=(50.0, -30.0, 20.0))
    r = simulate(thesis_plant(0.0), Controller(1e3, 0.3, (), feedforward), slew, 5.0, spun, n_output=51,
                 rtol=1e-11, atol=1e-16)
    assert np.abs(r.y[:, r.layout.omega_c]).max() > 2e-3
    assert r.attitude_error_rad.max() < 1e-9
    none = simulate(thesis_plant(0.0), Controller(1e3, 0.3, (), Feedforward.NONE), slew, 5.0, spun, n_output=51)
    assert none.attitude_error_rad.max() > 1e-3


def test_eq10_command_as_printed_and_integrated():
    """Eq 10: ω̇_c = (0.308, 7.896, −1.097) × 1e-5 sin(0.0079 t, 0.0126 t, 0.0105 t) rad/s²,
    α̈ = 1.1484e-4 sin(0.0209 t); from rest ω_c(t) = a/f (1 − cos f t)."""
    p = THESIS_PROFILE
    np.testing.assert_array_equal(p.rate_amplitudes, (0.308e-5, 7.896e-5, -1.097e-5))
    np.testing.assert_array_equal(p.rate_frequencies, (0.0079, 0.0126, 0.0105))
    assert (p.gimbal_amplitude, p.gimbal_frequency) == (1.1484e-4, 0.0209)
    r = simulate(thesis_plant(0.0), None, p, 20.0, InitialState(), n_output=5)
    a, f = np.array(p.rate_amplitudes), np.array(p.rate_frequencies)
    np.testing.assert_allclose(r.y[:, r.layout.omega_c], a / f * (1 - np.cos(np.outer(r.t, f))), rtol=1e-9, atol=1e-18)
    np.testing.assert_allclose(r.y[:, r.layout.alpha_rate],
                               p.gimbal_amplitude / p.gimbal_frequency * (1 - np.cos(p.gimbal_frequency * r.t)), rtol=1e-9)


def test_sample_period_hypothesis_reproduces_the_first_axis(thesis_control_study):
    h = thesis_control_study.hypotheses["zoh"]  # sample_period_hypothesis() on the preset
    assert h.critical_gains[0] == pytest.approx(THESIS_AXIS_INSTABILITY_GAINS[0], rel=1e-3)
    assert 0.015 < h.period_s < 0.021  # the 50–60 Hz of an attitude loop; reported, not asserted as fact


@pytest.mark.slow  # a refinement study: six 20 s runs, two of them fixed-step at 1 ms
def test_halving_the_tolerance_or_the_step_moves_the_figures_of_merit_by_under_1_percent():
    from brm.studies.thesis_control import thesis_run
    k = 5.12e6

    def fom(**options):
        f = thesis_run(k, n_output=401, **options).figures_of_merit()
        return np.array([f.rate_error_rad_s, f.angle_error_rad, f.t2_pointing_error_rad])

    np.testing.assert_allclose(fom(rtol=1e-8), fom(rtol=5e-9), rtol=1e-2)
    np.testing.assert_allclose(fom(fixed_step_s=2e-3), fom(fixed_step_s=1e-3), rtol=1e-2)
    np.testing.assert_allclose(fom(fixed_step_s=1e-3), fom(rtol=1e-10), rtol=1e-2)
