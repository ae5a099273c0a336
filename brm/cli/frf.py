"""``python -m brm frf`` (shim: ``python -m brm_dyn frf``): frequency responses of the damped models.

    python -m brm frf [--modal-set T.json,R.json | DIR:MODEL] [--frequency-scale S] [--n-modes N]
        [--layout TOML] [--damping-ratio ZETA] [--alpha DEG] [--omega-min W] [--omega-max W]
        [--points N] --out DIR

The spacecraft's transfer from the torque on it (per axis, N·m; the wheels apply −ḣ_W) to the
pointing error θ (rad) and to every modal coordinate, at gimbal angle α, and, for an FE pair, each
body's interface-force transfer at A (apparent mass: F_A per unit acceleration of A), all with
modal damping ζ (default 0.005 per mode; brm_dyn.control.frf states the models). Writes
DIR/frf_plant.csv, DIR/frf_interface_<body>.csv (FE pairs), DIR/frf.png (brm.report.frf_output),
replaced together. Exit codes as brm_kernel.cli.run_cli: 0 done, 2 bad input, 74 I/O, 70 internal
(traceback in DIR/brm-error.log, or DIR/brm_dyn-error.log through the shim).
"""

import argparse
import math
from pathlib import Path

import numpy as np

from brm.cli.common import BadInput, fe_pair
from brm_kernel.errors import not_allowed

PROG = "python -m brm frf"
DEFAULT_ZETA = 0.005


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The ``frf`` options (module doc)."""
    p.add_argument("--modal-set", dest="modal_set", metavar="T.json,R.json|DIR:MODEL",
                   help="an FE pair (default: the thesis preset plant)")
    p.add_argument("--frequency-scale", type=float, default=1.0, help="multiply every ω (default 1)")
    p.add_argument("--n-modes", type=int, dest="n_modes", help="first N modes of each FE set (default: all)")
    p.add_argument("--layout", help="layout TOML (default: brm_dyn's default layout)")
    p.add_argument("--damping-ratio", type=float, default=DEFAULT_ZETA, dest="damping_ratio", metavar="ZETA",
                   help=f"modal damping ratio ζ of every mode (default {DEFAULT_ZETA})")
    p.add_argument("--alpha", type=float, default=0.0, help="gimbal angle α, deg (default 0)")
    p.add_argument("--omega-min", type=float, default=0.1, dest="omega_min", help="rad/s (default 0.1)")
    p.add_argument("--omega-max", type=float, default=1000.0, dest="omega_max", help="rad/s (default 1000)")
    p.add_argument("--points", type=int, default=2000, help="log-spaced frequencies (default 2000)")
    p.add_argument("--out", required=True, help="output directory")


def _run(args, out: Path) -> int:
    from brm.report.frf_output import interface_csv, plant_csv, plot_frf
    from brm_dyn.control.frf import apparent_mass, plant_response
    from brm_dyn.sweeps.sweep import ModalSetRef, build_plant
    from brm_kernel.atomic import staged_files
    from brm_kernel.cli import EXIT_OK
    from modal_data.io import read_modal_set

    if not (0 < args.omega_min < args.omega_max < math.inf):
        raise BadInput(not_allowed("--omega-min/--omega-max", (args.omega_min, args.omega_max),
                                   "0 < omega-min < omega-max < inf (rad/s)"))
    if not 2 <= args.points <= 200_000:
        raise BadInput(not_allowed("--points", args.points, "2…200000"))
    if not (math.isfinite(args.damping_ratio) and args.damping_ratio >= 0):
        raise BadInput(not_allowed("--damping-ratio", args.damping_ratio, "a finite ζ ≥ 0"))
    pair = fe_pair(args.modal_set) if args.modal_set else (None, None)
    plant = build_plant(ModalSetRef(*pair, frequency_scale=args.frequency_scale, n_modes=args.n_modes,
                                    layout=args.layout))
    w = np.geomspace(args.omega_min, args.omega_max, args.points)
    alpha = math.radians(args.alpha)
    response = plant_response(plant, w, alpha, args.damping_ratio)
    header = f"{plant.name}; alpha = {args.alpha:g} deg; modal damping ratio zeta = {args.damping_ratio:g} every mode"
    interface = {}
    if pair[0] is not None:
        for path in pair:
            s = read_modal_set(path)
            if args.frequency_scale != 1.0:
                s = s.with_frequency_scale(args.frequency_scale)
            interface[s.body] = apparent_mass(s, w, args.damping_ratio, n_modes=args.n_modes)
    with staged_files(out) as stage:
        stage("frf_plant.csv", plant_csv(response, header))
        for body, m_app in interface.items():
            stage(f"frf_interface_{body}.csv", interface_csv(w, m_app, f"{body} at A; {header}"))
        stage("frf.png", writer=lambda tmp: plot_frf(tmp, response, interface, header))
    print(f"frf: {out / 'frf_plant.csv'}")
    return EXIT_OK


def main(args) -> int:
    """Run with parsed ``args``; the exit code of the module doc."""
    from brm.cli.common import run_in_directory

    return run_in_directory(getattr(args, "command_prog", PROG), args.out, lambda out: _run(args, out))
