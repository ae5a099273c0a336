"""The thesis's control results beside ours: Figure 18 and the gains where each axis goes unstable.

Figure 18 is rerun with the thesis-faithful configuration (``thesis_run``): Eq 8 without the
Eq 5 feedforward (``Controller.thesis``: τ = 0.01 s), the Eq 10 command, 10 nrad initial error
(``brm_dyn.simulation.scenario.THESIS_INITIAL``) and the thesis preset plant (Figure 17 ω, Figure 14's
pattern at half its largest physical scale: Figure 14 itself has no consistent solution of the
Eq 22 loop). The thesis prints one significant digit; ``within_printed_rounding`` is the test.

Its angle column is not the full rotation angle (ours is ~3× larger at every low gain) but the
angle between the commanded and actual t2 axis — for these errors, the t1 component of the
error's rotation vector: presumably arccos of a dot product of two axis directions, which in
double precision reads 0 below ~1.5e-8 rad. That explains its zero rows from K = 2.048e7 on,
not those at 1.28e6 and 5.12e6 (ours 1.4e-7 and 3.5e-8 there).

Thresholds: a continuous collocated PD is stable at every gain (``brm_dyn.control.linear``); the
sampled-data hypothesis puts the loss of stability at K_crit,i ≈ 2 I_eff,i / (τ T_s), I_eff
= I_S − Σ CᵀC (the inertia the fast rate loop sees). ``sample_period_hypothesis`` finds the T_s
(or RK4 step h) at which the linear model's first-axis K_crit is the thesis's 50.4e6 and what
the other axes then give; a hypothesis, not a finding: the Simulink model is not available.
"""

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from brm_dyn.control.laws import DISCRETIZATIONS, Controller
from brm_dyn.control.linear import critical_gains
from brm_dyn.plant import Plant, thesis_preset_plant
from brm_dyn.simulation.scenario import THESIS_DURATION_S, THESIS_INITIAL, THESIS_PROFILE
from brm_dyn.simulation.engagement import SimulationResult, simulate
from brm_kernel.thesis import (FIGURE18_ANGLE_ERROR_RAD, FIGURE18_GAIN, FIGURE18_N_STABLE,
                               FIGURE18_RATE_ERROR_RAD_S, THESIS_AXIS_INSTABILITY_GAINS)

# the thesis's angle measure, as we read it: arccos of the dot product of unit vectors in double
ARCCOS_RESOLUTION_RAD = math.sqrt(2.0 * np.finfo(float).epsneg)


def within_printed_rounding(value: float, printed: float) -> bool:
    """True if ``value`` rounds to ``printed`` at the thesis's one significant digit (a printed
    0 accepts anything below ARCCOS_RESOLUTION_RAD)."""
    if printed == 0:
        return abs(value) < ARCCOS_RESOLUTION_RAD
    e = math.floor(math.log10(abs(printed)))
    return abs(value - printed) <= 0.5 * 10.0**e * (1 + 1e-12)


def thesis_run(gain: float, plant: Plant | None = None, **options) -> SimulationResult:
    """One thesis-faithful 20 s run at PD gain ``gain`` (N·m); ``options`` go to simulate
    (e.g. rtol) or, for sample_period_s / loop_delay_s, to the controller."""
    plant = thesis_preset_plant() if plant is None else plant
    ctrl = {k: options.pop(k) for k in ("sample_period_s", "loop_delay_s") if k in options}
    options.setdefault("n_output", 2001)
    options.setdefault("rtol", 1e-9)
    return simulate(plant, Controller.thesis(gain, **ctrl), THESIS_PROFILE, THESIS_DURATION_S, THESIS_INITIAL,
                    **options)


@dataclass(frozen=True)
class Figure18Row:
    gain: float
    thesis_rate_rad_s: float
    rate_rad_s: float
    thesis_angle_rad: float
    angle_rad: float  # full rotation angle at 20 s
    t2_pointing_rad: float  # the measure the thesis's column matches

    @property
    def rate_within_rounding(self) -> bool:
        return within_printed_rounding(self.rate_rad_s, self.thesis_rate_rad_s)

    @property
    def angle_within_rounding(self) -> bool:
        return within_printed_rounding(self.t2_pointing_rad, self.thesis_angle_rad)


def figure18_rows(plant: Plant | None = None, n_rows: int = FIGURE18_N_STABLE, **options) -> list:
    """Figure 18's first ``n_rows`` rows (the stable gains) beside our figures of merit."""
    rows = []
    for i in range(n_rows):
        fm = thesis_run(FIGURE18_GAIN[i], plant, **options).figures_of_merit()
        rows.append(Figure18Row(FIGURE18_GAIN[i], FIGURE18_RATE_ERROR_RAD_S[i], fm.rate_error_rad_s,
                                FIGURE18_ANGLE_ERROR_RAD[i], fm.angle_error_rad, fm.t2_pointing_error_rad))
    return rows


@dataclass(frozen=True)
class ThresholdHypothesis:
    """What a sampled (or fixed-step) loop needs to lose stability where the thesis's did."""

    mechanism: str  # "zoh" (ZOH PD at T_s) or "rk4" (continuous PD, RK4 at step h)
    period_s: float  # the T_s or h that puts axis t1 at the thesis's first gain
    critical_gains: np.ndarray  # (3,) N·m, axes t1, t2, t3, at that period
    thesis_gains: tuple = THESIS_AXIS_INSTABILITY_GAINS

    def ratios(self) -> np.ndarray:
        """Our critical gains sorted ascending over the thesis's first/second/third."""
        return np.sort(self.critical_gains) / np.asarray(self.thesis_gains)


def sample_period_hypothesis(plant: Plant | None = None, mechanism: str = "zoh", rtol: float = 1e-5) -> ThresholdHypothesis:
    """Solve K_crit,t1(T) = 50.4e6 for T on the linear model (K_crit ∝ 1/T, so the root is
    bracketed by 0.5–2 × the rigid estimate 2 I_eff,1 / (τ K))."""
    plant = thesis_preset_plant() if plant is None else plant
    target = THESIS_AXIS_INSTABILITY_GAINS[0]

    def k_crit(T, axes=(0,)):
        options = dict(rtol=rtol, axes=axes, n_scan=30, k_low=1e5)
        if mechanism == "zoh":
            return critical_gains(plant, Controller.thesis(1e5, sample_period_s=T), **options)
        return critical_gains(plant, Controller.thesis(1e5), integrator_step_s=T, **options)

    tau = Controller.thesis(1.0).pd_law().time_constant[0]
    T0 = 2.0 * plant.effective_inertia(0.0)[0, 0] / (tau * target)
    T = scipy.optimize.brentq(lambda T: math.log(k_crit(T)[0] / target), 0.5 * T0, (1.6 if mechanism == "zoh" else 2.9) * T0,
                              rtol=1e-4)
    return ThresholdHypothesis(mechanism, float(T), k_crit(T, (0, 1, 2)))


# the nonlinear check of a linear threshold: axis t1 at these multiples of its linear K_crit
THRESHOLD_CHECK_FACTORS = (0.97, 1.03)
MARGIN_GAIN_N_M = 5.03e7  # Figure 18's loop: the thesis preset plant, tau = 0.01 s
MARGIN_ZETA = 0.005  # the modal damping the margins are computed with (undamped modes make them meaningless)


def damped_margins(plant: Plant | None = None) -> dict:
    """Gain crossovers of Figure 18's loop (gain MARGIN_GAIN_N_M, τ = 0.01 s) with modal damping
    MARGIN_ZETA on every mode, per axis: {axis name: {"ours": [(ω rad/s, phase margin deg)] from
    ``loop_crossings``, "python_control": the same from python-control's ``stability_margins``
    on ``loop_model``, or None where python-control is not installed}} (the two agree to 1e-6,
    tests/brm_dyn/control/test_linear.py)."""
    from brm_dyn.control.linear import AXES, loop_crossings, loop_model

    plant, ctrl = thesis_preset_plant() if plant is None else plant, Controller.thesis(MARGIN_GAIN_N_M)
    try:
        import control as ct
    except ImportError:
        ct = None
    out = {}
    for axis, name in enumerate(AXES):
        ours = [(c.omega_rad_s, c.margin) for c in loop_crossings(plant, ctrl, axis, zeta=MARGIN_ZETA,
                                                                   omega_rad_s=np.geomspace(1e-3, 1e4, 2000))
                if c.kind == "gain"]  # a coarser grid than the default: crossovers are refined by bisection
        theirs = None
        if ct is not None:
            _, pm, _, _, wgc, _ = ct.stability_margins(loop_model(plant, ctrl, axis, zeta=MARGIN_ZETA).to_control(),
                                                       returnall=True)
            theirs = [(float(w), float(m)) for w, m in zip(wgc, pm)]
        out[name] = {"ours": ours, "python_control": theirs}
    return out


@dataclass(frozen=True)
class ControlStudy:
    """The control–structure interaction results the report shows.

    figure18 : Figure18Row per stable Figure 18 gain (thesis preset).
    continuous_critical_gains : (3,) N·m of the continuous PD on the preset (inf: none to 1e11).
    hypotheses : {"zoh", "rk4"}: ThresholdHypothesis (preset plant).
    nonlinear_growth : {factor: growth of the attitude error over 3 s} of the nonlinear ZOH loop
        at factor × the linear K_crit,t1 (sample period of the "zoh" hypothesis); inf: diverged.
    fe_critical_gains : {label: (3,) N·m} of each FE plant's ZOH loop at that sample period
        (nan: no gain from 1e3 N·m on is stable).
    fe_growth_per_s : {label: ln(max |z|)/T_s (1/s)} of that loop at 1e5 N·m on every axis.
    nmp_notch_measure : max Re λ (1/s) of Figure 19's NMP-notch row (K = 5.1e7, notches at the
        preset's first three free-free frequencies, ζ_z = −1e-5, ζ_p = 1) on the linear model.
    nmp_notch_thresholds : {"zoh", "tustin"}: N·m, brm_dyn.control.linear.rate_loop_threshold of axis t1
        of that row's notches in the sampled loop at the "zoh" hypothesis's T_s, the compensators
        discretized each way.
    damped_margins : Figure 18's loop with modal damping, per axis (:func:`damped_margins`).
    """

    figure18: list
    continuous_critical_gains: np.ndarray
    hypotheses: dict
    nonlinear_growth: dict
    fe_critical_gains: dict
    fe_growth_per_s: dict
    nmp_notch_measure: float
    nmp_notch_thresholds: dict
    damped_margins: dict


def _growth_at(plant: Plant, gain_t1: float, sample_period_s: float) -> float:
    from brm_dyn.control.linear import REFERENCE_GAIN
    from brm_dyn.simulation.scenario import HOLD, InitialState
    from brm_dyn.simulation.engagement import StopRule

    ctrl = Controller.thesis((gain_t1, REFERENCE_GAIN, REFERENCE_GAIN), sample_period_s=sample_period_s)
    r = simulate(plant, ctrl, HOLD, 3.0, InitialState(attitude_error_rad=(1e-8, 0.0, 0.0)), n_output=31,
                 rtol=1e-8, stop=StopRule(rate_error_rad_s=1e-3))
    return math.inf if r.stop_reason else float(r.attitude_error_rad[r.t >= 2.0].max() / 1e-8)


def control_study(fe_plants: dict | None = None) -> ControlStudy:
    """Run the study (ControlStudy) on the thesis preset and the FE plants {label: Plant}."""
    from brm_dyn.control.laws import nmp_notch
    from brm_dyn.control.linear import clamped_axis_frequencies, closed_loop, rate_loop_threshold

    plant = thesis_preset_plant()
    hyp = {m: sample_period_hypothesis(plant, m) for m in ("zoh", "rk4")}
    T = hyp["zoh"].period_s
    k1 = hyp["zoh"].critical_gains[0]
    growth = {f: _growth_at(plant, f * k1, T) for f in THRESHOLD_CHECK_FACTORS}
    fe_plants = fe_plants or {}
    fe = {label: critical_gains(p, Controller.thesis(1e5, sample_period_s=T), n_scan=30, k_low=1e3)
          for label, p in fe_plants.items()}
    fe_growth = {label: math.log1p(closed_loop(p, Controller.thesis(1e5, sample_period_s=T)).stability_measure()) / T
                 for label, p in fe_plants.items()}
    free = clamped_axis_frequencies(plant, 0)[0]
    notches = tuple(nmp_notch(float(w), -1e-5, 1.0) for w in free[:3])
    nmp = closed_loop(plant, Controller.thesis(5.1e7, notches)).stability_measure()
    nmp_sampled = {m: rate_loop_threshold(plant, Controller.thesis(1e5, notches, sample_period_s=T, discretization=m),
                                          rtol=1e-5) for m in DISCRETIZATIONS}
    return ControlStudy(figure18_rows(plant), critical_gains(plant, Controller.thesis(1e5), n_scan=25, k_high=1e11),
                        hyp, growth, fe, fe_growth, nmp, nmp_sampled, damped_margins(plant))
