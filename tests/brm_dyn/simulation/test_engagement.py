"""The nonlinear rigid + flexible simulation (Eq 1–10, 22–23): invariants, closed forms, and
the growth rate of an unstable loop against the linearized eigenvalues."""

import math

import numpy as np
import pytest

from brm_dyn.control.laws import Controller, Feedforward, critical_gain, nmp_notch, single_axis_loop
from brm_dyn.errors import SimulationInputError, SimulationTimeout
from brm_dyn.plant import Plant, fe_plant, max_thesis_coupling_scale, thesis_plant
from brm_dyn.simulation.quaternion import error_quaternion, quaternion_dcm, rotation_quaternion
from brm_dyn.simulation.scenario import HOLD, THESIS_PROFILE, CommandProfile, InitialState
from brm_dyn.simulation.engagement import StopRule, simulate
from brm_dyn.simulation.state import N_RIGID, OMEGA, Q, WHEEL, StateLayout

TUMBLE = InitialState(body_rate_rad_s=(0.02, -0.01, 0.03), alpha_rate_rad_s=0.1)
SLEW = CommandProfile((1e-3, 2e-3, -1e-3), (0.5, 0.7, 0.3), 0.05, 1.0)


@pytest.fixture(scope="module")
def truss_plant(truss_sets, truss_layout):
    return fe_plant(truss_sets, truss_layout, n_modes=2)


def test_quaternion_helpers():
    q = rotation_quaternion([0.3, 0.0, 0.0])
    C = quaternion_dcm(q)
    np.testing.assert_allclose(C, [[1, 0, 0], [0, math.cos(0.3), math.sin(0.3)],
                                   [0, -math.sin(0.3), math.cos(0.3)]], atol=1e-15)
    qa, qb = rotation_quaternion([0.1, -0.2, 0.3]), rotation_quaternion([-0.4, 0.05, 0.2])
    np.testing.assert_allclose(quaternion_dcm(error_quaternion(qa, qb)),
                               quaternion_dcm(qb) @ quaternion_dcm(qa).T, atol=1e-14)


def test_torque_free_rigid_body_conserves_momentum_energy_and_unit_quaternion():
    r = simulate(thesis_plant(0.0), None, HOLD, 10.0, InitialState(body_rate_rad_s=(0.01, 0.02, -0.015)),
                 n_output=21)
    H = np.linalg.norm(r.angular_momentum_inertial(), axis=1)
    E = r.rigid_kinetic_energy()
    assert np.max(np.abs(H / H[0] - 1)) < 1e-8 and np.max(np.abs(E / E[0] - 1)) < 1e-8
    assert np.max(np.abs(r.quaternion_norm() - 1)) < 1e-9
    assert np.ptp(r.y[:, r.layout.omega], axis=0).max() > 1e-3  # it really tumbles


def test_constant_spin_matches_the_closed_form_quaternion():
    w = 0.2
    r = simulate(thesis_plant(0.0), None, HOLD, 5.0, InitialState(body_rate_rad_s=(w, 0.0, 0.0)), n_output=6)
    q = r.y[:, r.layout.q]
    np.testing.assert_allclose(q[:, 0], np.sin(0.5 * w * r.t), atol=1e-10)
    np.testing.assert_allclose(q[:, 3], np.cos(0.5 * w * r.t), atol=1e-10)


def test_zero_coupling_leaves_the_modes_at_rest():
    r = simulate(thesis_plant(0.0), Controller(2e4, 0.3), THESIS_PROFILE, 5.0,
                 InitialState(attitude_error_rad=(1e-6, -1e-6, 5e-7)), n_output=11)
    assert np.all(r.y[:, r.layout.eta] == 0) and np.all(r.y[:, r.layout.eta_rate] == 0)
    assert r.attitude_error_rad[0] > 0 and np.abs(r.rate_error_rad_s).max() > 0


@pytest.mark.parametrize("controller", [None, Controller(2e4, 0.3, (), Feedforward.FULL)])
def test_total_momentum_with_physical_fe_coupling_is_conserved(truss_plant, controller):
    r = simulate(truss_plant, controller, SLEW, 1.5, TUMBLE, n_output=16)
    H = r.angular_momentum_inertial()
    assert np.max(np.linalg.norm(H - H[0], axis=1)) < 1e-8 * np.linalg.norm(H[0])
    eta_rate = r.y[:, r.layout.eta_rate]
    assert np.abs(eta_rate).max() > 1e-4  # the modes take part
    # without the modal momentum C_τᵀ q̇_τ + C_ρᵀ q̇_ρ the "momentum" is not conserved
    modal = np.abs(eta_rate[:, :2] @ truss_plant.C_tau).max()
    assert modal > 1e3 * 1e-8 * np.linalg.norm(H[0])


def test_thesis_figure14_coupling_is_rejected_and_a_scaled_one_conserves_momentum():
    with pytest.raises(SimulationInputError, match="coupling"):
        thesis_plant(1.0)
    s = max_thesis_coupling_scale()
    assert 1e-3 < s < 1e-1  # Figure 14 is ~1e2 × too large (bound ratio ~1e4)
    with pytest.raises(SimulationInputError, match="bound ratio"):
        thesis_plant(1.01 * s)
    r = simulate(thesis_plant(0.5 * s), None, SLEW, 1.5, TUMBLE, n_output=11)
    H = r.angular_momentum_inertial()
    assert np.max(np.linalg.norm(H - H[0], axis=1)) < 1e-8 * np.linalg.norm(H[0])


def test_pd_small_angle_response_is_the_linear_second_order_form():
    plant = thesis_plant(0.0)
    I = plant.inertia(0.0)[0][0, 0]
    k, tau, th0 = 2.0e4, 0.3, 1e-6
    r = simulate(plant, Controller(k, tau, (), Feedforward.NONE), HOLD, 8.0,
                 InitialState(attitude_error_rad=(th0, 0.0, 0.0)), n_output=81)
    q_e = np.array([error_quaternion(y[r.layout.q_c], y[r.layout.q]) for y in r.y])
    theta = 2 * np.arctan2(q_e[:, 0], q_e[:, 3])
    wn = math.sqrt(k / (2 * I))  # Eq 8: I θ̈ + k τ θ̇ + (k/2) θ = 0
    z = tau * wn
    wd = wn * math.sqrt(1 - z * z)
    exact = th0 * np.exp(-z * wn * r.t) * (np.cos(wd * r.t) + z * wn / wd * np.sin(wd * r.t))
    np.testing.assert_allclose(theta, exact, rtol=0, atol=1e-6 * th0)
    np.testing.assert_allclose(r.attitude_error_rad, np.abs(exact), rtol=0, atol=1e-6 * th0)


def test_unstable_gain_grows_at_the_linearized_rate():
    I, c, w = 5949.0, 30.0, 7.0
    filt = (nmp_notch(w, -1e-5, 0.7),)
    loop = lambda k: single_axis_loop(I, [c], [w], k, 0.3, filt)  # noqa: E731
    kc = critical_gain(loop, 1e3, 1e8)
    plant = Plant(np.diag([I - 3000.0, 5000.0, 4000.0]), np.diag([3000.0, 4000.0, 5000.0]), np.array([w]),
                  np.zeros(0), np.array([[c, 0.0, 0.0]]), np.zeros((0, 3)), True, "one mode on t1")
    assert plant.inertia(0.0)[0][0, 0] == pytest.approx(I)
    rates = {}
    for f in (0.8, 1.5):
        ev = np.linalg.eigvals(loop(f * kc))
        r = simulate(plant, Controller(f * kc, 0.3, ((filt[0],), (), ()), Feedforward.NONE), HOLD, 25.0,
                     InitialState(attitude_error_rad=(1e-6, 0.0, 0.0)), rtol=1e-9, atol=1e-16, n_output=501)
        peak = [r.attitude_error_rad[(r.t >= a) & (r.t < a + 5)].max() for a in (10.0, 20.0)]
        rates[f] = (math.log(peak[1] / peak[0]) / 10.0, ev.real.max())
    assert rates[0.8][0] < 0 < rates[1.5][0]
    assert rates[1.5][0] == pytest.approx(rates[1.5][1], rel=0.1)


@pytest.mark.parametrize("kwargs, name", [(dict(duration_s=-1.0), "duration_s"), (dict(method="Euler"), "method"),
                                          (dict(n_output=1), "n_output")])
def test_bad_solver_settings(kwargs, name):
    with pytest.raises(SimulationInputError, match=name):
        simulate(thesis_plant(0.0), **kwargs)


def test_bad_plant_and_initial_state():
    with pytest.raises(SimulationInputError, match="C_tau"):
        Plant(np.eye(3), np.eye(3), np.array([1.0]), np.zeros(0), np.zeros((2, 3)), np.zeros((0, 3)), True)
    with pytest.raises(SimulationInputError, match="I_tau_B"):
        Plant(-np.eye(3), np.eye(3), np.array([1.0]), np.zeros(0), np.zeros((1, 3)), np.zeros((0, 3)), True)
    with pytest.raises(SimulationInputError, match="initial.eta"):
        simulate(thesis_plant(0.0), duration_s=1.0, initial=InitialState(eta=np.zeros(3)))


def test_compiled_right_hand_side_is_the_reference_one(truss_plant):
    """numba's derivative equals the plain-numpy one on random states (FE coupling, filters,
    full feedforward), and the StateLayout's named slots tile y."""
    from brm_dyn.control.laws import lead_lag
    from brm_dyn.simulation.engagement import _Equations
    ctrl = Controller(3e4, 0.2, ((lead_lag(2.0, 5.0, 0.5),), (), (lead_lag(3.0, 1.0, 0.7),)), Feedforward.FULL)
    rng = np.random.default_rng(3)
    ref, fast = (_Equations(truss_plant, ctrl, SLEW, c) for c in (False, True))
    n_y = N_RIGID + 2 * (truss_plant.n_tau + truss_plant.n_rho) + ref.block.n_states
    L = StateLayout.build(truss_plant.n_tau, truss_plant.n_rho, ref.block.n_states)
    assert (L.size, L.omega.start, L.wheel.start, L.omega_c.stop, L.controller.stop) == (n_y, OMEGA, WHEEL, N_RIGID, n_y)
    for _ in range(20):
        y = rng.normal(size=n_y)
        y[Q:Q + 4] /= np.linalg.norm(y[Q:Q + 4])
        for mode in (0, 1, 2):
            np.testing.assert_allclose(fast(0.7, y, mode, rng.normal(size=3)) if mode != 2 else fast(0.7, y, 2, y[:3]),
                                       ref(0.7, y, mode, rng.normal(size=3)) if mode != 2 else ref(0.7, y, 2, y[:3]),
                                       rtol=1e-12, atol=1e-12)


def test_a_fast_sampled_controller_approaches_the_continuous_one():
    """ZOH at T_s → 0 (with RK4 at h = T_s) converges to the continuous loop at first order."""
    plant, k = thesis_plant(0.1 * max_thesis_coupling_scale()), 2e4
    init = InitialState(attitude_error_rad=(1e-6, -2e-6, 5e-7))
    ref = simulate(plant, Controller(k, 0.3, (), Feedforward.NONE), THESIS_PROFILE, 4.0, init, n_output=5)
    errs = []
    for T in (4e-3, 2e-3):
        r = simulate(plant, Controller(k, 0.3, (), Feedforward.NONE, sample_period_s=T), THESIS_PROFILE, 4.0, init,
                     n_output=5, fixed_step_s=T)
        errs.append(np.abs(r.rate_error_rad_s - ref.rate_error_rad_s).max() / np.abs(ref.rate_error_rad_s).max())
    assert errs[1] < 1e-2 and 1.7 < errs[0] / errs[1] < 2.3


@pytest.mark.parametrize("fixed_step_s", [None, 1e-3])
def test_stop_rule_ends_a_diverging_run_past_its_rate_limit_and_times_out(fixed_step_s):
    plant = thesis_plant(0.5 * max_thesis_coupling_scale())
    notches = tuple(nmp_notch(w, -1e-5, 1.0) for w in (5.70592, 6.58839, 8.8875))  # diverges here
    ctrl = Controller.thesis(5.1e7, notches)
    init = InitialState(attitude_error_rad=(1e-8, 0.0, 0.0))
    r = simulate(plant, ctrl, THESIS_PROFILE, 20.0, init, rtol=1e-8, n_output=2001, fixed_step_s=fixed_step_s,
                 stop=StopRule(1e-6))
    assert r.stop_reason.startswith("|ω_c − ω| exceeded 1e-06 rad/s at t = ")
    t_stop = float(r.stop_reason.split("t = ")[1].split(" s")[0])
    assert r.t[-1] == pytest.approx(t_stop, abs=1e-3) and r.t[-2] < r.t[-1] < 20.0
    assert np.all(np.diff(r.t) > 0) and np.isfinite(r.y).all()
    e = np.abs(r.rate_error_rad_s).max(axis=1)
    assert e[:-1].max() < 1e-6 < e[-1]  # every row before the stop is under the limit
    assert simulate(plant, ctrl, THESIS_PROFILE, 1.0, init, stop=StopRule(1e3)).stop_reason == ""
    with pytest.raises(SimulationTimeout, match="wall-clock limit 1e-06 s"):
        simulate(plant, ctrl, THESIS_PROFILE, 20.0, init, fixed_step_s=fixed_step_s, stop=StopRule(wall_clock_s=1e-6))


def test_compiled_dopri5_gives_scipys_dop853_figures_of_merit(truss_plant):
    """The compiled Dormand–Prince 5(4) (the default) against scipy's DOP853 on an FE plant
    with filters, the Eq 10 command and an initial error: the same figures of merit to 1e-6."""
    from brm_dyn.control.laws import lead_lag
    ctrl = Controller(3e5, 0.05, (lead_lag(2.0, 5.0, 0.7),), Feedforward.NONE)
    init = InitialState(attitude_error_rad=(1e-8, -2e-8, 5e-9))
    fom = [simulate(truss_plant, ctrl, THESIS_PROFILE, 5.0, init, method=m, rtol=1e-10, n_output=501).figures_of_merit()
           for m in ("dopri5", "DOP853")]
    for key in ("rate_error_rad_s", "angle_error_rad", "t2_pointing_error_rad"):
        assert getattr(fom[0], key) == pytest.approx(getattr(fom[1], key), rel=1e-6)
