"""Integrating the nonlinear rigid + flexible BRM spacecraft under attitude control.

The public entry point is :func:`simulate` (plant, controller, command profile, duration,
initial state, integrator options) → :class:`SimulationResult` (time histories and the
Figure 18 figures of merit). The pieces it puts together live by concept:
``brm_dyn.plant`` (the two flexible bodies about B*), ``brm_dyn.simulation.scenario`` (Eq 10 command,
Eq 9 initial state, the thesis's 10 nrad), ``brm_dyn.control.laws`` (Eq 8, Eq 19 filters, Eq 5
feedforward, sample period and delay: ``Controller``), ``brm_dyn.simulation.state`` (the named slots of y),
``brm_dyn.simulation.dynamics`` (the right-hand side, Eq 1–10 and 22–23) and ``brm_dyn.simulation.quaternion``.

Integrators: a compiled Dormand–Prince 5(4) (``method="dopri5"``, the default; brm_dyn.simulation.compiled),
scipy's (DOP853, RK45, Radau, LSODA, BDF), or a fixed-step classical Runge–Kutta of step h
(``fixed_step_s``; what a fixed-step Simulink ode4 run does, also compiled).
Controllers: one LTI block on the attitude-error measurement (``Controller.block()``, any
registered law), continuous (its states are part of the ODE; the compiled right-hand side gets
its matrices) or sampled: the state is sampled every T_s, ḣ_W is computed from the sample by
the ZOH-discretized block and held for one period, optionally after a loop delay. The Eq 5
feedforward is added to the block's output in both.

Units SI; vectors in t components; quaternions scalar last.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from brm_dyn.control.laws import MEASUREMENT, ControlBlock, Controller, Feedforward
from brm_dyn.simulation.dynamics import (CONTROL_CONTINUOUS, CONTROL_HELD, CONTROL_OFF, angular_momentum,
                                         attitude_measurement, derivative)
from brm_dyn.errors import IntegrationError, SimulationInputError, SimulationTimeout, check
from brm_dyn.plant import Plant
from brm_dyn.simulation.quaternion import axis_pointing_angle, error_angle, error_quaternion, quaternion_dcm, rotation_vector
from brm_dyn.simulation.scenario import THESIS_PROFILE, CommandProfile, InitialState
from brm_dyn.simulation.state import N_RIGID, WHEEL, StateLayout, initial_vector

# "dopri5": the compiled Dormand–Prince 5(4) of brm_dyn.simulation.compiled (the default); the others are
# scipy.integrate's, stepping the (compiled or plain) right-hand side from Python.
METHODS = ("dopri5", "DOP853", "RK45", "Radau", "LSODA", "BDF")
# steps per call of a compiled integrator, between which the StopRule's wall clock is checked
CHUNK_STEPS = 20000
# The thesis reads its figures of merit "at 20 seconds" off a plotted history: the rate error is
# the largest |ω_c − ω| of the three axes over the last second (its envelope there).
RATE_WINDOW_S = 1.0
# Bounds of one run (the thesis's is 20 s): the histories are n_output × (13 + states) floats
DURATION_RANGE_S = (0.0, 1e4)
MAX_OUTPUT_SAMPLES = 1_000_000


@dataclass(frozen=True)
class FiguresOfMerit:
    """Figure 18's columns for one run, at the end time T (rad/s, rad).

    rate_error_rad_s: max over axes and t ∈ [T − RATE_WINDOW_S, T] of |ω_c − ω|;
    angle_error_rad: full rotation angle between actual and commanded attitude at T;
    t2_pointing_error_rad: angle between commanded and actual t2 axis at T (what the thesis's
    angle column matches, see the report); error_vector_rad (3,): the error's rotation vector
    (t components) at T; max_angle_error_rad: the largest full angle over the run."""

    rate_error_rad_s: float
    angle_error_rad: float
    t2_pointing_error_rad: float
    error_vector_rad: np.ndarray
    max_angle_error_rad: float

    def as_dict(self) -> dict:
        return {"rate_error_rad_s": self.rate_error_rad_s, "angle_error_rad": self.angle_error_rad,
                "t2_pointing_error_rad": self.t2_pointing_error_rad,
                **{f"error_t{i + 1}_rad": float(v) for i, v in enumerate(self.error_vector_rad)},
                "max_angle_error_rad": self.max_angle_error_rad}


@dataclass(frozen=True)
class SimulationResult:
    """Time histories: t (n_t,) s; y (n_t, n_y) the full state (``layout``); q_error (n_t, 4)
    the error quaternion; attitude_error_rad (n_t,) the full angle between actual and
    commanded attitude; rate_error_rad_s (n_t, 3) commanded minus actual rate (the middle
    plot of Figures 21–49); n_rhs right-hand-side evaluations."""

    t: np.ndarray
    y: np.ndarray
    layout: StateLayout
    plant: Plant = field(repr=False)
    n_rhs: int = 0
    stop_reason: str = ""  # why the run ended before duration_s (StopRule); "" if it did not

    @property
    def q_error(self) -> np.ndarray:
        return error_quaternion(self.y[:, self.layout.q_c], self.y[:, self.layout.q])

    @property
    def attitude_error_rad(self) -> np.ndarray:
        return error_angle(self.q_error)

    @property
    def rate_error_rad_s(self) -> np.ndarray:
        return self.y[:, self.layout.omega_c] - self.y[:, self.layout.omega]

    def pointing_error_rad(self, axis: int) -> np.ndarray:
        """(n_t,) angle between commanded and actual body axis ``axis`` (0, 1, 2 = t1, t2, t3)."""
        return axis_pointing_angle(self.q_error, axis)

    def final_attitude_error(self) -> float:
        return float(self.attitude_error_rad[-1])

    def max_rate_error(self, t_from: float = 0.0) -> float:
        """max over t ≥ t_from and the three axes of |ω_c − ω| (rad/s)."""
        return float(np.abs(self.rate_error_rad_s[self.t >= t_from]).max())

    def figures_of_merit(self) -> FiguresOfMerit:
        q_end = self.q_error[-1]
        return FiguresOfMerit(self.max_rate_error(self.t[-1] - RATE_WINDOW_S), float(error_angle(q_end)),
                              float(axis_pointing_angle(q_end, 1)), rotation_vector(q_end),
                              float(self.attitude_error_rad.max()))

    def quaternion_norm(self) -> np.ndarray:
        return np.linalg.norm(self.y[:, self.layout.q], axis=1)

    def angular_momentum_inertial(self) -> np.ndarray:
        """(n_t, 3) total H about B* (brm_dyn.simulation.dynamics), inertial components (N·m·s)."""
        L, p = self.layout, self.plant
        out = np.empty((self.t.size, 3))
        for i, y in enumerate(self.y):
            a = y[L.alpha]
            I_S, J, _ = p.inertia(a)
            c_rho = p.C_rho @ p.receiver_rotation(a)[0]
            H = angular_momentum(I_S, y[L.omega], J[:, 0], y[L.alpha_rate], p.C_tau, c_rho, y[L.eta_rate], y[L.wheel])
            out[i] = quaternion_dcm(y[L.q]).T @ H
        return out

    def rigid_kinetic_energy(self) -> np.ndarray:
        """½ ωᵀ I_S(α) ω (J), the rigid part only."""
        L = self.layout
        return np.array([0.5 * y[L.omega] @ self.plant.inertia(y[L.alpha])[0] @ y[L.omega] for y in self.y])


# a block that outputs nothing: the right-hand side's control arguments when the block is not
# integrated with the ODE (no controller, a sampled one, the feedforward alone)
_NO_BLOCK = ControlBlock(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((3, 0)), np.zeros((3, 3)),
                         np.zeros((3, len(MEASUREMENT))))


def _block_args(block: ControlBlock) -> tuple:
    """The right-hand side's (Wk, Ak, Bk, Ck, Dk) of a continuous block."""
    return tuple(np.ascontiguousarray(m, dtype=float) for m in (block.W, block.A, block.B, block.C, block.D))


class _Equations:
    """The right-hand side with its constant arrays bound (brm_dyn.simulation.dynamics.derivative)."""

    def __init__(self, plant: Plant, controller: Controller | None, profile: CommandProfile, compiled: bool,
                 zeta=0.0):
        self.f = _compiled().derivative if compiled else derivative
        self.n_calls = 0
        self.block = _NO_BLOCK if controller is None else controller.block()
        self.ff = Feedforward.NONE.code if controller is None else controller.feedforward.code
        z = plant.modal_damping(zeta)
        self.plant_args = (np.ascontiguousarray(plant.I_tau_B, float), np.ascontiguousarray(plant.J_rho, float),
                           np.ascontiguousarray(plant.omega_tau**2, float), np.ascontiguousarray(plant.omega_rho**2, float),
                           np.ascontiguousarray(2.0 * z[:plant.n_tau] * plant.omega_tau),
                           np.ascontiguousarray(2.0 * z[plant.n_tau:] * plant.omega_rho),
                           np.ascontiguousarray(plant.C_tau, float), np.ascontiguousarray(plant.C_rho, float),
                           bool(plant.receiver_coupling_rotates), profile.as_array())
        self.no_block_args = _block_args(_NO_BLOCK)
        self.block_args = self.no_block_args if self.block.is_discrete else _block_args(self.block)
        self.held = np.zeros(3)

    def args(self, control, held) -> tuple:
        """The right-hand side's arguments after (t, y), as one tuple (brm_dyn.simulation.compiled)."""
        return (*self.plant_args, *self.block_args, self.ff, control, np.ascontiguousarray(held, dtype=float))

    def __call__(self, t, y, control, held=None):
        self.n_calls += 1
        return self.f(float(t), y, *self.plant_args, *self.block_args, self.ff, control,
                      self.held if held is None else held)

    def law_parts(self, t, y_rigid_modal):
        """(e, −M_ff) at one sample: the block's blended measurement e = W m and the Eq 5
        feedforward, the latter from the same right-hand side with the block taken out."""
        ff = self.f(float(t), y_rigid_modal, *self.plant_args, *self.no_block_args, self.ff, CONTROL_CONTINUOUS,
                    self.held)[WHEEL:WHEEL + 3]
        return self.block.W @ attitude_measurement(y_rigid_modal), ff


class _SampledController:
    """A zero-order-hold controller: sample y at t_k = k T_s, ḣ_W,k = K_d[m_k] − M_ff(t_k),
    applied on [t_k + d, t_{k+1} + d) (d the loop delay); K_d the discrete controller block
    (its states are y's controller slots, updated at each sample)."""

    def __init__(self, eq: _Equations, controller: Controller, layout: StateLayout):
        self.eq, self.L = eq, layout
        self.T, self.d = float(controller.sample_period_s), float(controller.loop_delay_s)

    def output(self, t, y) -> np.ndarray:
        """ḣ_W,k from the sample y(t_k); advances the controller block's states inside y."""
        e, m = self.eq.law_parts(t, np.ascontiguousarray(y[:self.L.controller.start]))
        K, x = self.eq.block, y[self.L.controller].copy()
        y[self.L.controller] = K.A @ x + K.B @ e
        return K.C @ x + K.D @ e + m

    def breakpoints(self, duration_s) -> np.ndarray:
        n = int(np.floor(duration_s / self.T + 1e-9))
        samples = self.T * np.arange(n + 1)
        cuts = np.concatenate([samples, samples + self.d, [duration_s]])
        return np.unique(np.round(cuts[cuts <= duration_s], 12))


@dataclass(frozen=True)
class StopRule:
    """Ends a run early. ``rate_error_rad_s``: stop at the first integration step where
    max_i |ω_c,i − ω_i| exceeds it (the result ends there; ``stop_reason`` says so);
    ``wall_clock_s``: raise SimulationTimeout once the integration has run that long (s).
    Both checked after every step; None: no such limit."""

    rate_error_rad_s: float | None = None
    wall_clock_s: float | None = None

    def __post_init__(self):
        for key in ("rate_error_rad_s", "wall_clock_s"):
            v = getattr(self, key)
            check(v is None or (isinstance(v, (int, float)) and v > 0 and np.isfinite(v)), SimulationInputError,
                  f"stop.{key}", v, "None or a finite number > 0")


class _Stopped(Exception):
    """A StopRule's rate limit was passed at (t, y)."""

    def __init__(self, t: float, y: np.ndarray):
        super().__init__(t)
        self.t, self.y = t, y


class _Watch:
    """The checks of one run's StopRule (a callable after every step)."""

    def __init__(self, stop: StopRule, layout: StateLayout):
        self.stop, self.omega, self.omega_c = stop, layout.omega, layout.omega_c
        limit = stop.wall_clock_s
        self.deadline = np.inf if limit is None else time.perf_counter() + limit
        self.limit = np.inf if stop.rate_error_rad_s is None else stop.rate_error_rad_s

    def __call__(self, t: float, y: np.ndarray) -> None:
        if time.perf_counter() > self.deadline:
            raise SimulationTimeout(f"wall-clock limit {self.stop.wall_clock_s:g} s reached at t = {t:.4g} s")
        if np.abs(y[self.omega_c] - y[self.omega]).max() > self.limit:
            raise _Stopped(t, y.copy())


def _no_watch(t, y) -> None:
    return None


def watch_limit(watch) -> float:
    """The rate-error limit (rad/s) a compiled loop checks after every step: the StopRule's, or inf."""
    return getattr(watch, "limit", np.inf)


def _compiled():
    """brm_dyn.simulation.compiled, imported on first use: numba is loaded, and the kernels compiled
    or read from its disk cache, only when a run integrates."""
    from brm_dyn.simulation import compiled
    return compiled


def _compiled_status(status, t, y, method):
    """Raise for a compiled loop's early stop (brm_dyn.simulation.compiled status codes)."""
    compiled = _compiled()
    if status == compiled.RATE_LIMIT:
        raise _Stopped(t, y.copy())
    if status == compiled.STEP_UNDERFLOW:
        raise IntegrationError(f"{method}: step size underflow at t = {t:.6g} s (try method='Radau')")


def _rk4(eq, y, t0, t1, h, control, held, watch=_no_watch):
    """Classical Runge–Kutta from t0 to t1 in steps h (t1 − t0 a whole number of steps), the
    compiled loop of brm_dyn.simulation.compiled; ``watch(t, y)`` every CHUNK_STEPS steps (its rate limit
    inside the loop, after every step)."""
    compiled = _compiled()
    n = int(round((t1 - t0) / h))
    check(n >= 1 and abs(n * h - (t1 - t0)) <= 1e-9 * max(h, t1 - t0), SimulationInputError, "fixed_step_s", h,
          f"a step that divides every interval between sample and delay instants (here {t1 - t0:.6g} s)")
    args, done = eq.args(control, held), 0
    while done < n:
        y, steps, calls, status = compiled.rk4(t0 + done * h, n - done, h, y, CHUNK_STEPS, watch_limit(watch), args)
        done += steps
        eq.n_calls += calls
        _compiled_status(status, t0 + done * h, y, "RK4")
        watch(t0 + done * h, y)
    return y


def _dopri5(eq, y, t0, t1, t_inside, out, rtol, atol, control, held, first_step, watch=_no_watch):
    """brm_dyn.simulation.compiled's Dormand–Prince 5(4) from t0 to t1, landing on the output times
    ``t_inside`` (rows of ``out``); ``watch`` as _rk4's. Returns (y(t1), the next step size)."""
    compiled = _compiled()
    args, t, h, k = eq.args(control, held), t0, first_step or 0.0, 0
    while True:
        y, t, h, rows, calls, status = compiled.dopri5(t, t1, y, t_inside[k:], out[k:], rtol, atol, h, CHUNK_STEPS,
                                                       watch_limit(watch), args)
        k += rows
        eq.n_calls += calls
        _compiled_status(status, t, y, "dopri5")
        watch(t, y)
        if status == compiled.DONE:
            return y, h


def _adaptive(eq, y, t0, t1, t_inside, out, method, rtol, atol, control, held, first_step, watch=_no_watch):
    """Step scipy's ``method`` from t0 to t1, writing the dense output at ``t_inside`` into
    ``out`` and calling ``watch(t, y)`` after every step; returns (y(t1), the last step size,
    to start the next interval with)."""
    import scipy.integrate  # on use: the default compiled dopri5 needs none of it

    solver = getattr(scipy.integrate, method)(lambda t, z: eq(t, z, control, held), t0, y, t1, rtol=rtol,
                                              atol=atol, first_step=None if first_step is None else min(first_step, t1 - t0))
    k = 0
    while solver.status == "running":
        message = solver.step()
        if solver.status == "failed":
            raise IntegrationError(f"{method} failed at t = {solver.t:.6g} s: {message} "
                                   "(try method='Radau' or a looser rtol)")
        if k < t_inside.size and t_inside[k] <= solver.t:
            dense = solver.dense_output()
            while k < t_inside.size and t_inside[k] <= solver.t:
                out[k] = dense(t_inside[k])
                k += 1
        watch(solver.t, solver.y)
    return solver.y.copy(), (solver.step_size or None)


def simulate(plant: Plant, controller: Controller | None = None, profile: CommandProfile = THESIS_PROFILE,
             duration_s: float = 20.0, initial: InitialState = InitialState(), *, method: str = "dopri5",
             rtol: float = 1e-10, atol: float = 1e-14, n_output: int = 401, fixed_step_s: float | None = None,
             compiled: bool = True, stop: StopRule | None = None, zeta=0.0) -> SimulationResult:
    """Integrate the BRM equations of motion (brm_dyn.simulation.dynamics) over [0, ``duration_s``] (s).

    Parameters
    ----------
    plant : brm_dyn.plant.Plant (``thesis_preset_plant()``, ``thesis_plant``, ``fe_plant``).
    controller : brm_dyn.control.laws.Controller, or None for no wheel torque (ḣ_W = 0).
        ``Controller.thesis(K)`` is the thesis's configuration (τ = 0.01 s, no feedforward);
        its ``sample_period_s`` / ``loop_delay_s`` make the loop sampled-data.
    profile : the Eq 10 command (``THESIS_PROFILE``) or another CommandProfile (``HOLD``).
    initial : the Eq 9 state and an initial attitude error (``THESIS_INITIAL``: 10 nrad).
    method, rtol, atol : the adaptive integrator: "dopri5" (compiled Dormand–Prince 5(4), the
        default) or one of scipy's (DOP853, RK45; Radau/LSODA/BDF for stiff cases).
    fixed_step_s : a fixed step h (s) for classical RK4 instead (it must divide the sample period,
        the delay and the output interval duration_s / (n_output − 1)).
    n_output : number of equally spaced output times (≥ 2).
    compiled : scipy's methods step the numba-compiled right-hand side (False: the plain-numpy
        reference); "dopri5" and the fixed-step RK4 are compiled loops either way.
    stop : a StopRule (a rate-error limit ends the run early, the result then ends at that step
        and says so in ``stop_reason``; a wall-clock limit raises SimulationTimeout), or None.
    zeta : modal damping ratio ζ, one for every mode or one per mode (transmitter first; default
        0, undamped as the thesis): the 2ζω η̇ term of Eq 22 (brm_dyn.dynamics).

    Returns
    -------
    SimulationResult with the time histories and ``figures_of_merit()``.
    """
    lo, hi = DURATION_RANGE_S
    check(lo < duration_s <= hi, SimulationInputError, "duration_s", duration_s, f"{lo:g} < value ≤ {hi:g} s")
    check(method in METHODS, SimulationInputError, "method", method, f"one of {METHODS}")
    check(isinstance(n_output, int) and 2 <= n_output <= MAX_OUTPUT_SAMPLES, SimulationInputError, "n_output",
          n_output, f"an integer 2..{MAX_OUTPUT_SAMPLES}")
    check(0 < rtol < 1 and atol > 0, SimulationInputError, "rtol, atol", (rtol, atol), "0 < rtol < 1, atol > 0")
    if fixed_step_s is not None:
        check(np.isfinite(fixed_step_s) and 0 < fixed_step_s <= duration_s, SimulationInputError, "fixed_step_s",
              fixed_step_s, f"(0, duration_s = {duration_s}] s")
    eq = _Equations(plant, controller, profile, compiled, zeta)
    L = StateLayout.build(plant.n_tau, plant.n_rho, eq.block.n_states)
    assert L.eta.start == N_RIGID  # the right-hand side's fixed rigid slots
    y = initial_vector(L, initial)
    t_out = np.linspace(0.0, duration_s, n_output)
    if controller is None or controller.sample_period_s is None:
        sampled, cuts = None, np.array([0.0, duration_s])
        control = CONTROL_OFF if controller is None else CONTROL_CONTINUOUS
    else:
        sampled = _SampledController(eq, controller, L)
        cuts, control = sampled.breakpoints(duration_s), CONTROL_HELD
    if fixed_step_s is not None:
        cuts = np.unique(np.round(np.concatenate([cuts, t_out]), 12))
    out = np.full((n_output, L.size), np.nan)  # rows fill in time order; NaN: not reached
    watch = _no_watch if stop is None else _Watch(stop, L)
    try:
        y, k_out = _integrate(eq, y, cuts, t_out, out, sampled, fixed_step_s, method, rtol, atol, control, watch)
    except _Stopped as end:
        n = int(np.argmax(np.isnan(out[:, 0])))  # rows before the stop
        reason = f"|ω_c − ω| exceeded {stop.rate_error_rad_s:g} rad/s at t = {end.t:.4g} s"
        return SimulationResult(np.append(t_out[:n], end.t), np.vstack([out[:n], end.y]), L, plant, eq.n_calls,
                                reason)
    if k_out < n_output:
        out[k_out] = y
        k_out += 1
    assert k_out == n_output
    return SimulationResult(t_out, out, L, plant, eq.n_calls)


def _integrate(eq, y, cuts, t_out, out, sampled, fixed_step_s, method, rtol, atol, control, watch):
    """simulate's loop over the intervals between sample/delay/output cuts: (y at the end,
    output rows written)."""
    duration_s, n_output = t_out[-1], t_out.size
    first_step = None
    pending = []  # (time applied from, ḣ_W) of sampled outputs not yet in force
    held = np.zeros(3)
    k_out = 0
    for t0, t1 in zip(cuts[:-1], cuts[1:]):
        if sampled is not None:
            if abs(t0 / sampled.T - round(t0 / sampled.T)) < 1e-9:
                y = y.copy()
                pending.append((t0 + sampled.d, sampled.output(t0, y)))
            while pending and pending[0][0] <= t0 + 1e-12:
                held = pending.pop(0)[1]
        while k_out < n_output and t_out[k_out] <= t0 + 1e-12 * duration_s:
            out[k_out] = y
            k_out += 1
        if fixed_step_s is not None:
            y = _rk4(eq, y, t0, t1, fixed_step_s, control, held, watch)
            continue
        inside = t_out[(t_out > t0 + 1e-12 * duration_s) & (t_out < t1 - 1e-12 * duration_s)]
        if method == "dopri5":
            y, first_step = _dopri5(eq, y, t0, t1, inside, out[k_out:k_out + inside.size], rtol, atol, control, held,
                                    first_step, watch)
        else:
            y, first_step = _adaptive(eq, y, t0, t1, inside, out[k_out:k_out + inside.size], method, rtol, atol,
                                      control, held, first_step, watch)
        k_out += inside.size
    return y, k_out
