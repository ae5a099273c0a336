"""``python -m brm_dyn simulate``: one engagement of the nonlinear simulation, its time
histories and a three-panel plot like the thesis's Figures 21–49, and the linear closed loop.

    python -m brm_dyn simulate --gain K [--tau S] [--filter SPEC ...]
        [--modal-set T.json,R.json | DIR:MODEL] [--frequency-scale S] [--n-modes N] [--layout TOML]
        [--damping-ratio ZETA|Z1,Z2,…]
        [--feedforward none|transmitter|full] [--sample-period T_s] [--loop-delay D] [--discretization zoh|tustin]
        [--fixed-step H] [--duration S] [--initial-error RAD] [--rtol R] --out DIR

Defaults are the thesis's Figure 18 runs (brm.studies.thesis_control): the thesis preset plant
(Figure 17 ω, Figure 14 × half its physical maximum), τ = 0.01 s, no feedforward, the Eq 10
command, 10 nrad about t1, 20 s. ``--filter`` adds an Eq 19 compensator in series on every
axis, repeatable: ``lead:WZ,WP,ZETA[,ZETA_P]`` or ``lag:…`` (lead_lag), ``notch:WC,ZZ,ZP``,
``nmp:WC,ZZ,ZP`` (rad/s, dimensionless).

Writes DIR/simulation.csv (t_s; q_E1..q_E4; rate_error_t1..t3_rad_s = ω_c − ω; angle_error_rad,
the full angle; t2_pointing_error_rad), DIR/simulation.png (quaternion error, rate error,
pointing angle), DIR/figures_of_merit.json (FiguresOfMerit, why a diverged run stopped, the linear model's critical gains
and stability measure) and DIR/closed_loop.mat (brm_dyn.control.linear: A, B, C, D, Ts, names), all
replaced together or not at all, under the lock of DIR: each is a link into DIR/.simulate, the
run's generation, swapped in one step (brm_kernel.atomic.output_set). Exit codes as brm_kernel.cli.run_cli: 0 done, 2 bad input,
74 I/O, 70 internal error (traceback in a log file in DIR).
"""

import argparse
import io
import json
import math
from pathlib import Path

from brm.cli.common import add_formulation_options, bad_option, damping_ratio, fe_pair
from brm_dyn.control.laws import DISCRETIZATIONS, GAIN_RANGE_N_M, TIME_CONSTANT_RANGE_S
from brm_dyn.simulation.engagement import DURATION_RANGE_S, MAX_OUTPUT_SAMPLES
from modal_data.modal_set import FREQUENCY_SCALE_ALLOWED, frequency_scale_ok

import numpy as np

PROG = "python -m brm_dyn simulate"
# a run whose rate error passes this has diverged (1e9 × Figure 18's last stable rate error):
# it stops there and the files say so (stop_reason), instead of following the blow-up
DIVERGED_RATE_RAD_S = 1.0
# the files of one run: links into DIR/.simulate, the run's generation (brm_kernel.atomic.output_set)
OUTPUTS = ("simulation.csv", "simulation.png", "figures_of_merit.json", "closed_loop.mat")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``simulate`` options on the dispatcher's subparser (brm_dyn.__main__)."""
    p.add_argument("--gain", type=float, required=True, help="Eq 8 gain k, N·m (every axis)")
    p.add_argument("--tau", type=float, default=0.01, help="Eq 8 time constant τ, s (default 0.01, the thesis's)")
    p.add_argument("--filter", action="append", default=[], dest="filters", metavar="KIND:ARGS",
                   help="an Eq 19 compensator in series on every axis; repeatable (see below)")
    p.add_argument("--modal-set", dest="modal_set", metavar="T.json,R.json|DIR:MODEL",
                   help="an FE pair (default: the thesis preset)")
    p.add_argument("--frequency-scale", type=float, default=1.0, help="multiply every ω (default 1)")
    p.add_argument("--n-modes", type=int, dest="n_modes", help="first N modes of each FE set (default: all)")
    p.add_argument("--layout", help="layout TOML (default: brm_dyn's default layout)")
    p.add_argument("--damping-ratio", default="0", dest="damping_ratio", metavar="ZETA|Z1,Z2,…",
                   help="modal damping ratio ζ of every mode, or one per mode (transmitter first): the 2ζω η̇ "
                        "term of Eq 22 in the simulation and the linear model (default 0, as the thesis)")
    add_formulation_options(p)
    p.add_argument("--discretization", default="zoh", choices=DISCRETIZATIONS,
                   help="the compensators' discrete equivalents with --sample-period: zoh (default) or tustin")
    p.add_argument("--duration", type=float, default=20.0, help="simulated time, s (default 20)")
    p.add_argument("--initial-error", type=float, default=1e-8, dest="initial_error",
                   help="initial attitude error about t1, rad (default 1e-8, the thesis's 10 nrad)")
    p.add_argument("--rtol", type=float, default=1e-9,
                   help="relative tolerance of the compiled Dormand–Prince 5(4) (dopri5) integrator (default 1e-9; "
                        "--fixed-step replaces it by RK4)")
    p.add_argument("--n-output", type=int, default=2001, dest="n_output", help="output times (default 2001)")
    p.add_argument("--out", required=True, help="output directory")


def parse_filter(spec: str):
    """A SecondOrderFilter from ``KIND:A,B,C[,D]`` (module docstring)."""
    from brm_dyn.control.laws import lead_lag, nmp_notch, notch

    kind, _, values = spec.partition(":")
    try:
        numbers = [float(v) for v in values.split(",")]
    except ValueError:
        numbers = []
    sizes = {"lead": (3, 4), "lag": (3, 4), "notch": (3,), "nmp": (3,)}
    if kind not in sizes or len(numbers) not in sizes[kind]:
        raise bad_option("--filter", spec, "lead|lag:WZ,WP,ZETA[,ZETA_P] or notch|nmp:WC,ZZ,ZP")
    return {"lead": lead_lag, "lag": lead_lag, "notch": notch, "nmp": nmp_notch}[kind](*numbers)


def _configuration(args):
    """(plant, controller, initial state) from the options, every value checked."""
    from brm_dyn.control.laws import Controller, Feedforward
    from brm_dyn.simulation.scenario import InitialState
    from brm_dyn.sweeps.sweep import ModalSetRef, build_plant

    for name, value, (lo, hi), unit in (("--duration", args.duration, DURATION_RANGE_S, "s"),
                                        ("--gain", args.gain, GAIN_RANGE_N_M, "N·m"),
                                        ("--tau", args.tau, TIME_CONSTANT_RANGE_S, "s")):
        if not lo < value <= hi:
            raise bad_option(name, value, f"a number {lo:g} < value ≤ {hi:g} {unit}")
    if not frequency_scale_ok(args.frequency_scale):
        raise bad_option("--frequency-scale", args.frequency_scale, FREQUENCY_SCALE_ALLOWED)
    if not 2 <= args.n_output <= MAX_OUTPUT_SAMPLES:
        raise bad_option("--n-output", args.n_output, f"an integer 2..{MAX_OUTPUT_SAMPLES}")
    if not (math.isfinite(args.initial_error) and abs(args.initial_error) < 0.1):
        raise bad_option("--initial-error", args.initial_error, "|value| < 0.1 rad")
    if args.layout is not None and not Path(args.layout).is_file():
        raise bad_option("--layout", args.layout, "an existing layout TOML file")
    pair = fe_pair(args.modal_set) if args.modal_set else (None, None)
    plant = build_plant(ModalSetRef(*pair, frequency_scale=args.frequency_scale, n_modes=args.n_modes,
                                    layout=args.layout))
    compensators = tuple(parse_filter(s) for s in args.filters)
    controller = Controller(args.gain, args.tau, compensators, Feedforward(args.feedforward), args.sample_period,
                            args.loop_delay, discretization=args.discretization)
    return plant, controller, InitialState(attitude_error_rad=(args.initial_error, 0.0, 0.0))


def _histories_csv(result) -> bytes:
    q = result.q_error
    columns = {"t_s": result.t, **{f"q_E{i + 1}": q[:, i] for i in range(4)},
               **{f"rate_error_t{i + 1}_rad_s": result.rate_error_rad_s[:, i] for i in range(3)},
               "angle_error_rad": result.attitude_error_rad, "t2_pointing_error_rad": result.pointing_error_rad(1)}
    buf = io.StringIO()
    buf.write(",".join(columns) + "\n")
    np.savetxt(buf, np.column_stack(list(columns.values())), delimiter=",", fmt="%.17g")
    return buf.getvalue().encode()


def plot_histories(result, title: str, path) -> None:
    """Figures 21–49's three panels: quaternion error q_E,1..3 (and 1 − q_E4), rate error
    ω_c − ω per axis (rad/s), pointing angle (rad, full angle and t2-axis angle)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 9))
    axes = fig.subplots(3, 1, sharex=True)
    q = result.q_error
    for i in range(3):
        axes[0].plot(result.t, q[:, i], label=f"q_E{i + 1}")
        axes[1].plot(result.t, result.rate_error_rad_s[:, i], label=f"t{i + 1}")
    axes[0].plot(result.t, 1.0 - np.abs(q[:, 3]), label="1 − |q_E4|", ls=":")
    axes[2].semilogy(result.t, np.maximum(result.attitude_error_rad, 1e-300), label="full angle")
    axes[2].semilogy(result.t, np.maximum(result.pointing_error_rad(1), 1e-300), label="t2 axis", ls="--")
    for ax, label in zip(axes, ("quaternion error", "ω_c − ω (rad/s)", "pointing error (rad)")):
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")  # "best" scans every point of every line
    axes[2].set_xlabel("t (s)")
    fig.suptitle(title, fontsize=10)
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.06, top=0.95, hspace=0.12)  # tight_layout measures text
    fig.savefig(path, format="png", dpi=110, metadata={"Software": None})


def _run(args, out: Path) -> int:
    from brm_dyn.control.linear import closed_loop, critical_gains
    from brm_dyn.simulation.scenario import THESIS_PROFILE
    from brm_dyn.simulation.engagement import StopRule, simulate
    from brm_kernel.atomic import output_set

    plant, controller, initial = _configuration(args)
    zeta = damping_ratio(args.damping_ratio)
    zeta_modes = plant.modal_damping(zeta)  # checked before the run: count and range
    result = simulate(plant, controller, THESIS_PROFILE, args.duration, initial, rtol=args.rtol,
                      n_output=args.n_output, fixed_step_s=args.fixed_step,
                      stop=StopRule(rate_error_rad_s=DIVERGED_RATE_RAD_S), zeta=zeta)
    fm = result.figures_of_merit()
    model = closed_loop(plant, controller, zeta=zeta)
    k_crit = critical_gains(plant, controller, zeta=zeta, n_scan=30)
    summary = {"plant": plant.name, "gain_N_m": args.gain, "time_constant_s": args.tau, "filters": args.filters,
               "feedforward": args.feedforward, "sample_period_s": args.sample_period, "loop_delay_s": args.loop_delay,
               "discretization": args.discretization,
               "fixed_step_s": args.fixed_step, "duration_s": args.duration, "rhs_evaluations": result.n_rhs,
               "modal_damping_ratio": zeta_modes.tolist(),
               "stop_reason": result.stop_reason,
               "figures_of_merit": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in fm.as_dict().items()},
               "linear_stability_measure": model.stability_measure(),
               "linear_stability_measure_meaning": "max |z| - 1" if model.is_discrete else "max Re(lambda), 1/s",
               "linear_critical_gain_N_m": [float(k) if math.isfinite(k) else str(k) for k in k_crit],
               "linear_critical_gain_meaning": "per axis, the other axes at brm_dyn.control.linear.REFERENCE_GAIN; 'inf': "
                                               "stable up to 1e11 N m; 'nan': no stable gain in the scan"}
    title = (f"{plant.name}: k = {args.gain:g} N·m, τ = {args.tau:g} s"
             + (f", T_s = {args.sample_period:g} s" if args.sample_period else "") + (", " + " + ".join(args.filters)
                                                                                     if args.filters else ""))
    with output_set(out, ".simulate", OUTPUTS) as g:
        (g / "simulation.csv").write_bytes(_histories_csv(result))
        plot_histories(result, title, g / "simulation.png")
        (g / "figures_of_merit.json").write_text(json.dumps(summary, indent=2, allow_nan=True) + "\n")
        model.save_mat(g / "closed_loop.mat")
    if result.stop_reason:
        print(f"diverged: {result.stop_reason}")
    print(f"rate error (max |ω_c − ω|, last 1 s) {fm.rate_error_rad_s:.3e} rad/s; angle error {fm.angle_error_rad:.3e} "
          f"rad (t2 axis {fm.t2_pointing_error_rad:.3e}); linear K_crit per axis {k_crit} N·m")
    print(f"wrote {out / 'simulation.csv'}, simulation.png, figures_of_merit.json, closed_loop.mat")
    return 0


def main(args) -> int:
    """Run the simulate command (module docstring); returns the exit code (brm_kernel.cli)."""
    from brm.cli.common import run_in_directory

    return run_in_directory(PROG, args.out, lambda out: _run(args, out))
