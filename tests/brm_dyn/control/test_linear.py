"""The linear closed-loop model (brm_dyn.control.linear) against closed forms, python-control, the
nonlinear simulation (small-angle responses and stability thresholds), and a .mat reader."""

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.io

from brm_dyn.control.laws import Controller, Feedforward
from brm_dyn.control.linear import (REFERENCE_GAIN, clamped_axis_frequencies, closed_loop, critical_gains, loop_crossings,
                            loop_model, loop_transfer, plant_model, refined_crossing_gain, rk4_step_model,
                            sampled_critical_gains, unit_circle_gains)
from brm_dyn.plant import fe_plant, thesis_plant, thesis_preset_plant
from brm_dyn.simulation.quaternion import rotation_vector
from brm_dyn.simulation.scenario import HOLD, InitialState
from brm_dyn.simulation.engagement import StopRule, simulate

THETA0 = np.array([1.0e-9, -2.0e-9, 0.5e-9])


@pytest.fixture(scope="module")
def truss_plant(truss_sets, truss_layout):
    return fe_plant(truss_sets, truss_layout, n_modes=3)


@pytest.fixture(scope="module")
def preset():
    return thesis_preset_plant()


def _nonlinear_theta(plant, controller, t_end, n, zeta=0.0):
    r = simulate(plant, controller, HOLD, t_end, InitialState(attitude_error_rad=tuple(THETA0)), rtol=1e-11,
                 atol=1e-22, n_output=n, zeta=zeta)
    return r.t, rotation_vector(r.q_error)


@pytest.mark.parametrize("plant_name", ["preset", "truss_plant"])
def test_small_angle_response_matches_the_nonlinear_simulation(plant_name, request):
    """An initial 2.3 nrad error, PD (Eq 8, no command): θ(t) of expm(A t) x0 against the
    nonlinear simulation to 1e-6 of its peak, continuous and ZOH at 10 ms."""
    plant = request.getfixturevalue(plant_name)
    ctrl = Controller((2e5, 3e5, 2.5e5), 0.3, (), Feedforward.NONE)
    t, theta = _nonlinear_theta(plant, ctrl, 3.0, 31)
    model = closed_loop(plant, ctrl)
    x0 = np.zeros(model.A.shape[0])
    x0[:3] = THETA0
    lin = model.step_response(t, x0)[:, :3]
    assert np.abs(theta).max() > 0.3 * np.abs(THETA0).max()
    np.testing.assert_allclose(theta, lin, rtol=0, atol=1e-6 * np.abs(theta).max())
    # sampled: x_{k+1} = A x_k against the nonlinear ZOH loop at the sample instants
    T = 0.01
    ctrl_d = Controller((2e5, 3e5, 2.5e5), 0.3, (), Feedforward.NONE, sample_period_s=T)
    t, theta = _nonlinear_theta(plant, ctrl_d, 3.0, 31)
    disc = closed_loop(plant, ctrl_d)
    x = np.zeros(disc.A.shape[0])
    x[:3] = THETA0
    lin = []
    for k in range(301):
        if k % 10 == 0:
            lin.append(x[:3].copy())
        x = disc.A @ x
    np.testing.assert_allclose(theta, np.array(lin), rtol=0, atol=1e-6 * np.abs(theta).max())


def test_continuous_collocated_pd_has_no_critical_gain_and_a_sampled_one_does(preset):
    assert np.all(np.isinf(critical_gains(preset, Controller.thesis(1e5), k_high=1e10, n_scan=25)))
    T = 0.02
    k = critical_gains(preset, Controller.thesis(1e5, sample_period_s=T), n_scan=30)
    estimate = 2.0 * np.diag(preset.effective_inertia(0.0)) / (0.01 * T)  # rate-loop gain 2 per sample
    np.testing.assert_allclose(k, estimate, rtol=5e-3)


def test_linear_and_nonlinear_sampled_thresholds_agree(preset):
    """Axis t1 of the ZOH loop at T_s = 20 ms: stable in the nonlinear simulation at 0.95 ×
    the linear critical gain, growing at 1.05 ×."""
    T = 0.02
    k_lin = critical_gains(preset, Controller.thesis(1e5, sample_period_s=T), axes=(0,), n_scan=30)[0]
    growth = {}
    for f in (0.95, 1.05):
        ctrl = Controller.thesis((f * k_lin, REFERENCE_GAIN, REFERENCE_GAIN), sample_period_s=T)
        r = simulate(preset, ctrl, HOLD, 3.0, InitialState(attitude_error_rad=(1e-8, 0.0, 0.0)), n_output=61,
                     fixed_step_s=T / 4, stop=StopRule(rate_error_rad_s=1e-3))
        growth[f] = np.inf if r.stop_reason else r.attitude_error_rad[r.t >= 2.0].max() / 1e-8
    assert growth[0.95] < 10.0 and growth[1.05] > 1e3


def test_collocated_zeros_interlace_the_poles(preset, truss_plant):
    for plant in (preset, truss_plant):
        for axis in range(3):
            poles, zeros = clamped_axis_frequencies(plant, axis)
            assert zeros.size == poles.size
            assert np.all(zeros <= poles * (1 + 1e-9)) and np.all(poles[:-1] <= zeros[1:] * (1 + 1e-9))
    control = pytest.importorskip("control")
    for axis in range(3):
        sys = plant_model(truss_plant).to_control()[axis, axis]  # θ_i / u_i
        z = np.sort(np.abs(control.zeros(sys).imag))
        p = np.sort(np.abs(control.poles(sys).imag))
        poles, zeros = clamped_axis_frequencies(truss_plant, axis)
        np.testing.assert_allclose(z[z > 1e-6][::2], zeros, rtol=1e-6)
        np.testing.assert_allclose(p[p > 1e-6][::2], poles, rtol=1e-8)


def test_rigid_loop_phase_margin_is_the_closed_form():
    """Rigid axis: L = k (1/2 + τ s)/(I s²); at |L| = 1 the phase margin is atan(2 τ ω_c)."""
    plant = thesis_plant(0.0)
    ctrl = Controller.thesis(2e6)
    gains = [c for c in loop_crossings(plant, ctrl, 1, omega_rad_s=np.geomspace(1.0, 1e3, 400)) if c.kind == "gain"]
    assert len(gains) == 1
    I, k, tau = plant.inertia(0.0)[0][1, 1], 2e6, 0.01
    w = math.sqrt((k * k * tau * tau + math.sqrt(k**4 * tau**4 + k * k * I * I)) / (2 * I * I))  # |L| = 1
    assert gains[0].omega_rad_s == pytest.approx(w, rel=1e-6)
    assert gains[0].margin == pytest.approx(math.degrees(math.atan(2 * tau * w)), rel=1e-6)


def test_rk4_step_model_is_the_rk4_polynomial():
    plant = thesis_plant(0.0)
    model = closed_loop(plant, Controller.thesis(1e6))
    h = 0.013
    lam = np.linalg.eigvals(model.A)
    z = lam * h
    expected = np.sort_complex(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(rk4_step_model(model, h).A)), expected, atol=1e-9)


@pytest.mark.parametrize("plant_name", ["preset", "truss_plant"])
def test_damped_nonlinear_simulation_matches_the_damped_linear_model(plant_name, request):
    """Modal damping 2ζω η̇ in the nonlinear Eq 22 rows (ζ per mode, here 0.5 %…5 %) against the
    linear model's D = diag(0, 2ζΩ): θ(t) to 1e-6 of its peak; and it is not the undamped answer."""
    plant = request.getfixturevalue(plant_name)
    zeta = np.linspace(0.005, 0.05, plant.n_tau + plant.n_rho)
    ctrl = Controller((2e5, 3e5, 2.5e5), 0.3, (), Feedforward.NONE)
    t, theta = _nonlinear_theta(plant, ctrl, 3.0, 31, zeta)
    x0 = np.zeros(closed_loop(plant, ctrl).A.shape[0])
    x0[:3] = THETA0
    lin = closed_loop(plant, ctrl, zeta=zeta).step_response(t, x0)[:, :3]
    np.testing.assert_allclose(theta, lin, rtol=0, atol=1e-6 * np.abs(theta).max())
    undamped = closed_loop(plant, ctrl).step_response(t, x0)[:, :3]
    assert np.abs(undamped - lin).max() > 1e-4 * np.abs(theta).max()


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_python_control_margins_of_the_damped_loop_equal_our_crossings(preset, axis):
    """Figure 18's loop (thesis preset, k = 5.03e7 N·m, τ = 0.01 s) with ζ = 0.005: python-control's
    stability_margins on loop_model is finite (the issue's undamped loop gave gm 0.11, pm −3° at
    1.2e-7 rad/s) and its gain crossover and phase margin equal loop_crossings' to 1e-6; its only
    phase crossovers lie below 1e-3 rad/s (the rigid double integrator's −180° as ω → 0, outside
    loop_crossings' grid). loop_model's own response equals loop_transfer to 1e-10."""
    ct = pytest.importorskip("control")
    ctrl = Controller.thesis(5.03e7)
    L = loop_model(preset, ctrl, axis, zeta=0.005)
    w = np.geomspace(0.1, 1e3, 7)
    ss = np.array([(L.C @ np.linalg.solve(1j * x * np.eye(L.A.shape[0]) - L.A, L.B))[0, 0] for x in w])
    np.testing.assert_allclose(ss, loop_transfer(preset, ctrl, axis, w, zeta=0.005), rtol=1e-10)
    gm, pm, _, wpc, wgc, _ = ct.stability_margins(L.to_control(), returnall=True)
    ours = loop_crossings(preset, ctrl, axis, zeta=0.005)
    gains = [c for c in ours if c.kind == "gain"]
    assert len(gains) == len(wgc) == 1 and np.all(np.isfinite(pm)) and np.all(np.isfinite(gm))
    assert wgc[0] == pytest.approx(gains[0].omega_rad_s, rel=1e-6)
    assert pm[0] == pytest.approx(gains[0].margin, rel=1e-6)
    assert not [c for c in ours if c.kind == "phase"] and np.all(np.asarray(wpc) < 1e-3)


def test_modal_damping_moves_the_modal_poles_left(truss_plant):
    p0 = plant_model(truss_plant).poles()
    p1 = plant_model(truss_plant, zeta=0.02).poles()
    flex = np.abs(p1.imag) > 1e-6
    assert np.abs(p0.real).max() < 1e-6 and np.all(p1[flex].real < 0)


def test_exports_keep_names_and_matrices(preset, tmp_path):
    model = closed_loop(preset, Controller.thesis(5e6, sample_period_s=0.02, loop_delay_s=0.005))
    assert model.A.shape[0] == len(model.states) and model.B.shape[1] == len(model.inputs) == 3
    assert model.C.shape[0] == len(model.outputs) == 9 and model.sample_period_s == 0.02
    path = model.save_mat(tmp_path / "loop.mat")
    back = scipy.io.loadmat(path)
    np.testing.assert_array_equal(back["A"], model.A)
    assert back["Ts"].item() == 0.02
    assert [str(s[0]) for s in back["states"].ravel()] == list(model.states)
    control = pytest.importorskip("control")
    sys = model.to_control()
    assert sys.dt == 0.02 and list(sys.input_labels) == list(model.inputs)
    np.testing.assert_array_equal(sys.A, model.A)
    assert isinstance(sys, control.StateSpace)


def _sampled_theta(model, n_steps, every):
    """θ of x_{k+1} = A x_k from θ(0) = THETA0 at every ``every``-th sample."""
    x = np.zeros(model.A.shape[0])
    x[:3] = THETA0
    out = []
    for k in range(n_steps + 1):
        if k % every == 0:
            out.append(x[:3].copy())
        x = model.A @ x
    return np.array(out)


def test_delayed_linear_model_matches_the_nonlinear_simulation_with_a_delay(preset):
    """Issue 22: dropping the loop delay from the linear ZOH model went unnoticed (it moves the
    5 ms critical gain ×2.2). θ at the samples of a 10 ms loop with a 5 ms delay, linear against
    nonlinear to 1e-6 of the peak; the undelayed model is 100× further off."""
    T, d = 0.01, 0.005
    ctrl = Controller((2e5, 3e5, 2.5e5), 0.3, (), Feedforward.NONE, sample_period_s=T, loop_delay_s=d)
    t, theta = _nonlinear_theta(preset, ctrl, 3.0, 31)
    lin = _sampled_theta(closed_loop(preset, ctrl), 300, 10)
    tol = 1e-6 * np.abs(theta).max()
    np.testing.assert_allclose(theta, lin, rtol=0, atol=tol)
    undelayed = _sampled_theta(closed_loop(preset, replace(ctrl, loop_delay_s=0.0)), 300, 10)
    assert np.abs(theta - undelayed).max() > 100 * tol


def _independent_critical_gain(plant, T, other_gain=REFERENCE_GAIN, tau=0.01):
    """Axis t1's lowest unstable gain of the sampled PD loop built here from scipy's ZOH of the
    plant (not brm_dyn's hold_transition), bisected on max |z| = 1 (+ the same 1e-9 margin)."""
    import scipy.signal
    P = plant_model(plant)
    Ad, Bd, *_ = scipy.signal.cont2discrete((P.A, P.B, P.C, P.D), T, method="zoh")

    def unstable(k1):
        k = np.array([k1, other_gain, other_gain])
        E = np.diag(0.5 * k) @ P.C[:3] + np.diag(k * tau) @ P.C[3:]
        return np.abs(np.linalg.eigvals(Ad - Bd @ E)).max() > 1.0 + 1e-9
    lo, hi = 1e6, 1e9
    assert not unstable(lo) and unstable(hi)
    while hi / lo - 1.0 > 1e-8:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
    return hi


# the ZOH sample period at which the preset's axis t1 loses stability at the thesis's 5.04e7 N·m
# (brm.studies.thesis_control.sample_period_hypothesis, rounded)
HYPOTHESIS_T_S = 0.0177050792


def test_sampled_critical_gain_is_pinned_to_1e_minus_4(preset):
    """Issue 22: moving the discrete stability boundary to |z| = 1.01 moved K_crit by 0.28 %,
    enough to call 5.04e7 stable (the thesis's rows are 0.2 % apart)."""
    ours = critical_gains(preset, Controller.thesis(1e5, sample_period_s=HYPOTHESIS_T_S), axes=(0,), n_scan=30,
                          k_low=1e5)[0]
    np.testing.assert_allclose(ours, _independent_critical_gain(preset, HYPOTHESIS_T_S), rtol=1e-5)
    np.testing.assert_allclose(ours, 5.04e7, rtol=1e-4)


def test_zoh_compensators_lower_the_sampled_nmp_notch_threshold(preset):
    """Figure 19's NMP notches (at the first three free-free frequencies, ζ_z = −1e-5, ζ_p = 1)
    in the sampled loop: unstable at every gain (their slow roots), the fast rate-loop root
    leaves the unit circle at 3.68e7 N·m with ZOH compensators and at the PD's own 5.04e7 with
    Tustin ones."""
    from brm_dyn.control.laws import nmp_notch
    from brm_dyn.control.linear import rate_loop_threshold
    notches = tuple(nmp_notch(float(w), -1e-5, 1.0) for w in clamped_axis_frequencies(preset, 0)[0][:3])
    zoh = rate_loop_threshold(preset, Controller.thesis(1e5, notches, sample_period_s=HYPOTHESIS_T_S))
    tustin = rate_loop_threshold(preset, Controller.thesis(1e5, notches, sample_period_s=HYPOTHESIS_T_S,
                                                           discretization="tustin"))
    np.testing.assert_allclose([zoh, tustin], [3.6817e7, 5.0400e7], rtol=1e-4)


def test_loop_crossings_lists_no_phase_crossover_at_an_undamped_zero(preset):
    """Issue 22: the 180° phase flip at each undamped zero of the collocated loop was listed as
    a phase crossover (with the grid's |L| as its "gain margin"); a continuous crossing, here
    the −360° of a wide NMP notch at 300 rad/s above every mode, is still found, once."""
    from brm_dyn.control.laws import nmp_notch
    zeros = clamped_axis_frequencies(preset, 0)[1]
    phase = [c for c in loop_crossings(preset, Controller.thesis(5e6), 0) if c.kind == "phase"]
    assert not [c for c in phase if np.min(np.abs(zeros / c.omega_rad_s - 1.0)) < 1e-2], phase
    notched = [c for c in loop_crossings(preset, Controller.thesis(5e6, (nmp_notch(300.0, -0.5, 1.0),)), 0)
               if c.kind == "phase"]
    assert len(notched) == 1 and 50.0 < notched[0].omega_rad_s < 300.0, notched


def test_unit_circle_gains_closed_forms():
    """x⁺ = (a − k b) x leaves the unit circle at z = −1, k = (1 + a)/b; the companion loop
    z² − z + (1/2 + k) has |z|² = 1/2 + k, a complex pair on the circle at k = 1/2."""
    k, z = unit_circle_gains(np.array([[0.5]]), np.array([[-0.25]]), np.array([[1.0]]))
    np.testing.assert_allclose(k, [6.0], rtol=1e-12)
    np.testing.assert_allclose(z, [-1.0], atol=1e-12)
    A0, u, c = np.array([[0.0, 1.0], [-0.5, 1.0]]), np.array([[0.0], [1.0]]), np.array([[-1.0, 0.0]])
    k, z = unit_circle_gains(A0, u, c)
    np.testing.assert_allclose(k, [0.5], rtol=1e-12)
    np.testing.assert_allclose(z, [0.5 + 0.5j * math.sqrt(3.0)], atol=1e-12)  # z² − z + 1 = 0
    assert refined_crossing_gain(A0, u, c, z[0] * np.exp(1e-6j)) == pytest.approx(0.5, rel=1e-14)


@pytest.mark.parametrize("options", [{"sample_period_s": 0.02}, {"sample_period_s": 0.02, "loop_delay_s": 0.005},
                                     {"sample_period_s": 0.02, "discretization": "tustin"}])
def test_direct_sampled_critical_gains_equal_the_bisection(preset, options):
    """The unit-circle crossings give critical_gains' scan and bisection to 1e-7 (its rtol 1e-9; the
    two differ by ~1e-8, the eigenvalues' own rounding at the crossing) on the thesis plant, with a
    loop delay and with the Tustin equivalent too."""
    controller = Controller.thesis(1e5, **options)
    direct = sampled_critical_gains(preset, controller)
    assert np.all(np.isfinite(direct))
    np.testing.assert_allclose(direct, critical_gains(preset, controller, rtol=1e-9), rtol=1e-7)
