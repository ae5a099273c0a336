"""Speed of the 20 s thesis engagement (brm_dyn.simulation.engagement.simulate) against today's
implementation — the pre-split simulation.py, loaded from git (commit BASELINE_COMMIT) — in the
same run, with the figures of merit of both (they must agree) and of a halved tolerance.

Cases: the thesis preset (Figure 17 ω, 5 + 5 modes) and FE beam sets of 10 modes per body
(coarse Timoshenko beam, fem), unscaled and ×0.1 (the thesis's flexibility factor); Eq 8
without feedforward, τ = 0.01 s, Eq 10 command, 10 nrad about t1, rtol 1e-9 (old: scipy's DOP853
on the numpy right-hand side; new: simulate's default, the compiled Dormand–Prince 5(4) calling
the compiled right-hand side; "rtol/2": the new one at half the tolerance). Target
(issue 13): ≥ 50× real time with the thesis set, ≥ 10× with the FE sets. Printed, not asserted.

Run: python bench/simulation_speed.py   (about a minute; the first run compiles the right-hand
side with numba, ~10 s, cached on disk after that)
"""

import importlib.util
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from brm_dyn.control.laws import Controller
from brm_dyn.spacecraft.layout import BODIES
from brm_dyn.plant import THESIS_PRESET_COUPLING_FRACTION, fe_plant, max_thesis_coupling_scale
from brm_dyn.simulation.scenario import THESIS_INITIAL, THESIS_PROFILE
from brm_dyn.simulation.engagement import simulate

BASELINE_COMMIT = "692c7f2"  # main just before the split (issue 12 item 4)
GAINS = (2e4, 5.03e7)
DURATION_S = 20.0
RTOL = 1e-9


def baseline_module():
    """The pre-split brm_dyn/simulation/engagement.py as a module (git show of BASELINE_COMMIT)."""
    root = Path(__file__).resolve().parents[1]
    src = subprocess.run(["git", "-C", str(root), "show", f"{BASELINE_COMMIT}:brm_dyn/simulation/engagement.py"],
                         capture_output=True, text=True, check=True).stdout
    path = Path(tempfile.mkdtemp()) / "simulation_baseline.py"
    path.write_text(src)
    spec = importlib.util.spec_from_file_location("simulation_baseline", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def beam_sets(scale):
    from fem.attachment import BaseRegion
    from fem.body import preset
    from fem.modal_export import as_modal_set
    from fem.model import build_model
    from fem.modes import cantilever_modes
    return {b: as_modal_set(cantilever_modes(build_model(preset(b), "beam", "coarse"), BaseRegion(), 10))
            .with_frequency_scale(scale) for b in BODIES}


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main():
    old = baseline_module()
    plants = {"thesis preset (5+5 modes)": (old.thesis_plant(THESIS_PRESET_COUPLING_FRACTION * max_thesis_coupling_scale()),)}
    for scale in (1.0, 0.1):
        sets = beam_sets(scale)
        plants[f"FE beam 10+10 modes, ω×{scale:g}"] = (old.fe_plant(sets), fe_plant(sets))
    simulate(fe_plant(beam_sets(0.1)), Controller.thesis(1e5), duration_s=0.1)  # compile once, outside the timing
    init_old = old.InitialState(attitude_error_rad=THESIS_INITIAL.attitude_error_rad)
    print(f"{'plant':<30} {'gain':>9} {'old s':>7} {'new s':>7} {'× real time old/new':>20} {'speed-up':>8} "
          f"{'rate err old / new / new rtol/2':>40} {'angle err old / new':>26}")
    for label, pair in plants.items():
        p_old = pair[0]
        p_new = pair[-1] if len(pair) > 1 else None
        if p_new is None:
            from brm_dyn.plant import thesis_preset_plant
            p_new = thesis_preset_plant()
        for k in GAINS:
            r_old, t_old = timed(lambda: old.simulate(p_old, old.Controller(k, 0.01, (), old.Feedforward.NONE),
                                                      old.THESIS_PROFILE, DURATION_S, init_old, rtol=RTOL, n_output=2001))
            r_new, t_new = timed(lambda: simulate(p_new, Controller.thesis(k), THESIS_PROFILE, DURATION_S, THESIS_INITIAL,
                                                  rtol=RTOL, n_output=2001))
            r_half = simulate(p_new, Controller.thesis(k), THESIS_PROFILE, DURATION_S, THESIS_INITIAL, rtol=RTOL / 2,
                              n_output=2001)
            f_new, f_half = r_new.figures_of_merit(), r_half.figures_of_merit()
            rate_old = r_old.max_rate_error(DURATION_S - 1.0)
            print(f"{label:<30} {k:9.3g} {t_old:7.2f} {t_new:7.2f} {DURATION_S / t_old:9.1f} / {DURATION_S / t_new:8.1f} "
                  f"{t_old / t_new:8.1f} {rate_old:12.6e} / {f_new.rate_error_rad_s:12.6e} / {f_half.rate_error_rad_s:12.6e}"
                  f" {r_old.final_attitude_error():12.6e} / {f_new.angle_error_rad:12.6e}")
    print("\nold = today's implementation (git", BASELINE_COMMIT + "); new = compiled dopri5 + compiled right-hand side")
    return 0


if __name__ == "__main__":
    sys.exit(main())
