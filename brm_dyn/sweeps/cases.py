"""The built-in case lists that rerun the thesis's Figures 18–20.

The printed rows are brm_kernel.thesis's (FIGURE18_*, FIGURE19_ROWS, FIGURE20_ROWS; section
V.D–E, τ = 0.01 s, 10 nrad initial pointing error, Eq 10 command, 20 s): targets carried
beside our numbers in each Case, never outputs. A printed angle of 0 is below the thesis's
angle resolution. Figure 18 also gets the two gains its text names without a table row:
81.92e6 (Figure 28, "the system instability is obvious") and 85.7e6 ("the second axis is
unstable").

Figure 19 puts non-minimum-phase notches "at the first three modes": here the first three
free-free frequencies at α = 0 of the case's own plant (Eq 25, rotation-only), so each modal
set is notched at its own modes; the table records the frequencies used.
"""

import numpy as np

from brm_dyn.control.laws import THESIS_TIME_CONSTANT_S, lead_lag, nmp_notch
from brm_dyn.errors import SimulationInputError, check
from brm_dyn.freefree.eigen import assemble_free_free, free_free_eigen
from brm_dyn.plant import Plant
from brm_dyn.sweeps.sweep import Case, ModalSetRef, ThesisRow, build_plant
from brm_kernel.thesis import (FIGURE18_ANGLE_ERROR_RAD, FIGURE18_GAIN, FIGURE18_N_STABLE, FIGURE18_RATE_ERROR_RAD_S,
                               FIGURE19_ROWS, FIGURE20_ROWS, FIGURE28_GAIN, THESIS_AXIS_INSTABILITY_GAINS)

TABLES = ("18", "19", "20")
N_NOTCHED_MODES = 3


def free_free_rad_s(plant: Plant) -> np.ndarray:
    """Elastic Eq 25 roots at α = 0 of the plant's rotation-only Eq 24, ascending (rad/s)."""
    rot = plant.receiver_rotation(0.0)[0]
    M, K = assemble_free_free(plant.omega_tau, plant.omega_rho, plant.C_tau, plant.C_rho @ rot,
                              plant.inertia(0.0)[0])
    return free_free_eigen(M, K, 3, np.zeros(1)).omega_rad_s[0].real


def figure18_cases(ref: ModalSetRef, **options) -> list[Case]:
    """Uncompensated PD at every Figure 18 gain (and the two the text names), ascending;
    ``options``: further Case fields."""
    rows = [(k, ThesisRow(r, a, "stable" if i < FIGURE18_N_STABLE else "unstable"))
            for i, (k, r, a) in enumerate(zip(FIGURE18_GAIN, FIGURE18_RATE_ERROR_RAD_S, FIGURE18_ANGLE_ERROR_RAD))]
    rows += [(k, ThesisRow(None, None, "unstable")) for k in (FIGURE28_GAIN, THESIS_AXIS_INSTABILITY_GAINS[1])]
    return [Case("18", ref, k, THESIS_TIME_CONSTANT_S, thesis=th, **options)
            for k, th in sorted(rows, key=lambda r: r[0])]


def figure19_cases(ref: ModalSetRef, **options) -> list[Case]:
    """The Figure 19 rows: three NMP notches at the plant's first three free-free modes."""
    omega = free_free_rad_s(build_plant(ref))[:N_NOTCHED_MODES]
    return [Case("19", ref, k, THESIS_TIME_CONSTANT_S, tuple(nmp_notch(float(w), zz, zp) for w in omega),
                 f"NMP notch ×{omega.size}", thesis=ThesisRow(r, a, "stable"), **options)
            for k, zz, zp, r, a in FIGURE19_ROWS]


def figure20_cases(ref: ModalSetRef, **options) -> list[Case]:
    """The Figure 20 rows: one Eq 19 phase-lag filter (ω_p < ω_z) per row."""
    return [Case("20", ref, k, THESIS_TIME_CONSTANT_S, (lead_lag(float(wz), float(wp), float(zz), float(zp)),),
                 "phase lag", thesis=ThesisRow(r, a, "stable"), **options)
            for k, wz, wp, zz, zp, r, a in FIGURE20_ROWS]


BUILDERS = {"18": figure18_cases, "19": figure19_cases, "20": figure20_cases}


def table_cases(table: str, refs, **options) -> list[Case]:
    """The cases of Figure ``table`` ("18", "19" or "20") for every modal set of ``refs``."""
    check(table in BUILDERS, SimulationInputError, "table", table, f"one of {TABLES}")
    return [c for ref in refs for c in BUILDERS[table](ref, **options)]


def modal_set_refs(fe_pairs=(), frequency_scales=(1.0, 0.1), **ref_options) -> list[ModalSetRef]:
    """The thesis set, then each FE pair (transmitter JSON, receiver JSON) at every frequency
    scale (the thesis ran its FE sets unscaled and ×0.1); ``ref_options``: ModalSetRef fields
    for the FE pairs (n_modes, layout)."""
    refs = [ModalSetRef()]
    refs += [ModalSetRef(t, r, s, **ref_options) for t, r in fe_pairs for s in frequency_scales]
    return refs
