"""Figure 18–20 style sweep: PD gain (Eq 8, τ = 0.01 s) against the rate and angle error at
20 s of the nonlinear rigid + flexible simulation (brm_dyn.simulation.engagement), Eq 10 command, 10 nrad
initial pointing error (split equally over t1, t2, t3), Eq 5 transmitter feedforward.

Plants (neither is the thesis's, so the numbers are not expected to match Figure 18):
- "thesis ω": Figure 17 single-body ω with the Figure 14 coupling pattern scaled to half its
  largest physical size (Figure 14 itself makes I_S − Σ CᵀC indefinite — brm_dyn.freefree.thesis_case —
  so the exact algebraic-loop solution of Eq 22 diverges; the thesis's Simulink run cannot
  have solved that loop consistently);
- "FE beam": coarse Timoshenko beam sets for both bodies (fem), ω × 0.1 (the thesis's
  flexibility factor), attached at the base centre, default layout.
Plain PD here is collocated (sensor and wheels on the rigid {B}) on an undamped but passive
plant, so no gain destabilizes it (tests/brm_dyn/control/test_laws.py checks the linearized loop
up to 1e10): the thesis's loss of stability at 5.04e7 is not reproduced. Also printed: rows
with the Figure 20 lag filter and Figure 19 NMP notches (at our plant's first three free-free
frequencies). Nothing is asserted.

Run: python bench/pd_gain_sweep.py [--no-fe]   (about 8 min on one core: the NMP notch rows go
unstable in our plants and the solver follows the blow-up for ~3 min each)
"""

import argparse
import time

import numpy as np

from brm_dyn.control.laws import lead_lag, nmp_notch
from brm_dyn.spacecraft.layout import BODIES
from brm_dyn.control.laws import Controller
from brm_dyn.plant import fe_plant, max_thesis_coupling_scale, thesis_plant
from brm_dyn.simulation.scenario import THESIS_PROFILE, InitialState
from brm_dyn.simulation.engagement import simulate
from brm_dyn.sweeps.cases import free_free_rad_s
from brm_kernel.thesis import FIGURE18_GAIN

TIME_CONSTANT_S = 0.01
INITIAL = InitialState(attitude_error_rad=tuple(np.full(3, 1e-8 / np.sqrt(3))))


def beam_plant():
    from fem.attachment import BaseRegion
    from fem.body import preset
    from fem.modal_export import as_modal_set
    from fem.model import build_model
    from fem.modes import cantilever_modes
    sets = {b: as_modal_set(cantilever_modes(build_model(preset(b), "beam", "coarse"), BaseRegion(), 5))
            .with_frequency_scale(0.1) for b in BODIES}
    return fe_plant(sets)


def run(plant, controller):
    t0 = time.perf_counter()
    r = simulate(plant, controller, THESIS_PROFILE, 20.0, INITIAL, n_output=2001)
    return r.max_rate_error(19.0), r.final_attitude_error(), time.perf_counter() - t0


def sweep(label, plant):
    ff = free_free_rad_s(plant)
    print(f"\n== {label}: {plant.name}; bound ratio {plant.bound_ratio():.3f}; "
          f"free-free ω (rad/s) {np.array2string(ff[:6], precision=3)}")
    print(f"{'gain':>12} {'compensator':<26} {'max |ω_c−ω| 19–20 s':>21} {'angle err 20 s':>15} {'cpu s':>6}")
    rows = [(k, "none", ()) for k in FIGURE18_GAIN]
    rows += [(k, "lag 14/6, ζ 1/1.5", (lead_lag(14.0, 6.0, 1.0, 1.5),)) for k in (5.1e7, 2.58e8)]
    notches = tuple(nmp_notch(float(w), -1e-5, 1.0) for w in ff[:3])
    rows += [(5.1e7, "NMP notch ×3, ζ −1e-5/1", notches)]
    for k, name, comp in rows:
        rate, angle, cpu = run(plant, Controller(k, TIME_CONSTANT_S, comp))
        print(f"{k:12.4g} {name:<26} {rate:21.3e} {angle:15.3e} {cpu:6.1f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-fe", action="store_true", help="skip the FE beam plant (needs fem)")
    args = ap.parse_args()
    sweep("thesis ω, Figure 14 × ½ physical maximum", thesis_plant(0.5 * max_thesis_coupling_scale()))
    if not args.no_fe:
        sweep("FE beam (coarse), ω × 0.1", beam_plant())
    print("\nFigure 18 (thesis): rate error 5e-6 … 5e-10 rad/s from K = 5e3 to 5.03e7, unstable from 5.04e7.")


if __name__ == "__main__":
    main()
