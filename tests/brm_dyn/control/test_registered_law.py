"""A control law registered by the user (here, in the test) reaches the nonlinear simulation, the
linear closed loop and the sweeps through brm_dyn.control.laws.register_law alone."""

import numpy as np
import pytest

from brm_dyn.control.laws import LAWS, ControlBlock, Controller, Feedforward, register_law
from brm_dyn.errors import ControlInputError
from brm_dyn.control.linear import MARGINAL, closed_loop
from brm_dyn.plant import thesis_plant
from brm_dyn.simulation.engagement import simulate
from brm_dyn.simulation.scenario import HOLD, InitialState
from brm_dyn.sweeps.sweep import Case, ModalSetRef, build_plant, run_case, sweep_table

LAW = "test_rolled_off_pd"
ROLL_OFF_RAD_S, TAU_S = 20.0, 0.3


def rolled_off_pd(gain, roll_off_rad_s, time_constant):
    """ḣ_W,i = k_i ω_r/(s + ω_r) [q_iE q_4E + τ ω_iE]: one first-order roll-off state per axis,
    the measurement weighted by B (W the identity)."""
    weights = np.hstack([np.eye(3), time_constant * np.eye(3)])
    return ControlBlock(-roll_off_rad_s * np.eye(3), roll_off_rad_s * weights, np.diag(gain), np.zeros((3, 6)))


@pytest.fixture
def registered():
    register_law(LAW, rolled_off_pd)
    yield LAW
    LAWS.pop(LAW)


def _controller(gain, **options):
    return Controller(gain, law=LAW, parameters={"roll_off_rad_s": ROLL_OFF_RAD_S, "time_constant": TAU_S},
                      feedforward=Feedforward.NONE, **options)


def test_a_registered_law_drives_the_simulation_and_the_linear_model_alike(registered):
    """The nonlinear run from a 1 µrad error under no command against the linear closed loop's
    free response from the same θ(0): the same θ(t) (2 q_E,vec) to 1e-5 of θ(0)."""
    plant, k = thesis_plant(0.0), 2e4
    theta0 = np.array([1e-6, -2e-6, 5e-7])
    ctrl = _controller(k)
    r = simulate(plant, ctrl, HOLD, 10.0, InitialState(attitude_error_rad=tuple(theta0)), n_output=101)
    assert r.layout.controller.stop - r.layout.controller.start == 3  # the law's roll-off states ride in y
    model = closed_loop(plant, ctrl)
    assert model.states[-3:] == ("controller_1", "controller_2", "controller_3")
    x0 = np.zeros(model.A.shape[0])
    x0[:3] = theta0
    theta_linear = model.step_response(r.t, x0=x0)[:, :3]
    theta_run = 2.0 * r.q_error[:, :3]
    assert np.abs(theta_run - theta_linear).max() < 1e-5 * np.abs(theta0).max()  # 1.4e-7 measured
    assert np.abs(theta_run[-1]).max() < 0.5 * np.abs(theta0).max()  # it acted: the error decays
    # the rigid rotation and the roll-off, 3 poles per axis, in the left half plane; the modes
    # (no coupling in this plant) stay on the imaginary axis
    poles = model.poles()
    assert model.stability_measure() <= MARGINAL and np.sum(poles.real < -1e-6) == 9


def test_a_registered_law_runs_as_a_sweep_case(registered):
    """A Case names the law and its parameters; run_case's linear column is closed_loop's."""
    case = Case("user", ModalSetRef(), 2e4, compensator="none", law=LAW, duration_s=6.0,
                law_parameters=(("roll_off_rad_s", ROLL_OFF_RAD_S), ("time_constant", TAU_S)))
    out = run_case(case)
    assert out["status"] == "stable", out["reason"]
    expected = closed_loop(build_plant(case.modal_set), _controller(2e4)).stability_measure()
    assert out["linear_stability"] == pytest.approx(expected, rel=1e-12)
    row = sweep_table([case], [out]).iloc[0]
    assert row["law"] == LAW and "roll_off_rad_s" in row["law_parameters"]


def test_an_unknown_law_is_named_with_the_registered_ones():
    with pytest.raises(ControlInputError, match="law = .absent.*pd"):
        Controller(1e4, law="absent")


def test_a_factory_result_is_checked():
    """A factory must return a ControlBlock of consistent shapes, named in the one-line error."""
    register_law("test_not_a_block", lambda gain: np.diag(gain))
    try:
        with pytest.raises(ControlInputError, match="factory result = 'ndarray'"):
            Controller(1e4, law="test_not_a_block")
    finally:
        LAWS.pop("test_not_a_block")
    with pytest.raises(ControlInputError, match=r"ControlBlock.B \(shape\) = \(1, 5\).*1 x 6"):
        ControlBlock([[-1.0]], [[1.0] * 5], [[1.0]] * 3, np.zeros((3, 6)))
