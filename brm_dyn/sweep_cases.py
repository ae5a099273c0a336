"""The thesis's Figures 18–20 as printed, and the built-in case lists that rerun them.

Printed rows (section V.D–E, τ = 0.01 s throughout, 10 nrad initial pointing error, Eq 10
command, 20 s): targets shown beside our numbers, never outputs. The thesis's angle column is
"0" below its arccos resolution (stored as None here). Figure 18 also gets the two gains its
text names without a table row: 81.92e6 (Figure 28, "the system instability is obvious") and
85.7e6 ("the second axis is unstable").

Figure 19 puts non-minimum-phase notches "at the first three modes": here the first three
free-free frequencies at α = 0 of the case's own plant (Eq 25, rotation-only), so each modal
set is notched at its own modes; the table records the frequencies used.
"""

import numpy as np

from brm_dyn.control import THESIS_TIME_CONSTANT_S, lead_lag, nmp_notch
from brm_dyn.errors import SimulationInputError, check
from brm_dyn.freefree import assemble_free_free, free_free_eigen
from brm_dyn.plant import Plant
from brm_dyn.sweep import Case, ModalSetRef, ThesisRow, build_plant

# (gain N·m, max rate error at 20 s rad/s, angle error at 20 s rad or None for "0", status)
FIGURE18 = (
    (5e3, 5e-6, 3e-5, "stable"), (2e4, 1e-6, 8e-6, "stable"), (8e4, 3e-7, 2e-6, "stable"),
    (3.2e5, 1e-7, 3e-7, "stable"), (1.28e6, 2e-8, None, "stable"), (5.12e6, 5e-9, None, "stable"),
    (2.048e7, 1e-9, None, "stable"), (5.03e7, 5e-10, None, "stable"), (5.04e7, 5e-4, 4e-4, "unstable"),
    (9.36e7, 7e-4, 6e-4, "unstable"))
FIGURE18_GAINS_N_M = tuple(row[0] for row in FIGURE18)
FIGURE18_TEXT_ONLY = ((8.192e7, "unstable"), (8.57e7, "unstable"))
# (gain, ζ_z, ζ_p, rate, angle) of the NMP notches at the first three modes
FIGURE19 = ((5.1e7, -1e-5, 1.0, 5e-8, None), (6e7, -1e-5, 0.7, 4e-7, None), (5.5e7, -1e-5, 0.7, 3e-7, None))
# (gain, ω_z rad/s, ω_p rad/s, ζ_z, ζ_p, rate, angle) of the phase-lag filters
FIGURE20 = (
    (5.1e7, 14, 6, 1, 1.5, 5e-10, None), (6e7, 14, 6, 1, 1.5, 4e-10, None),
    (8.6e7, 14, 6, 1, 1.5, 3e-10, None), (9.5e7, 14, 6, 1, 1.5, 3e-10, None),
    (1.05e8, 14, 6, 1, 1.5, 3e-10, None), (1.15e8, 14, 6, 1, 1.5, 2e-10, None),
    (1.25e8, 14, 6, 1, 1.5, 2e-10, None), (1.4e8, 14, 6, 1, 1.5, 1.8e-10, None),
    (1.6e8, 14, 6, 1, 1.5, 1.5e-10, None), (2.58e8, 14, 6, 1, 1.5, 1e-10, None),
    (2.58e8, 20, 6, 0.3, 0.33, 1.2e-10, None), (2.58e8, 20, 6, 0.3, 0.35, 1.2e-10, None),
    (2.58e8, 20, 6, 0.2, 0.21, 1.2e-10, None), (5e8, 20, 6, 0.2, 0.21, 5e-11, None))
TABLES = ("18", "19", "20")
N_NOTCHED_MODES = 3


def free_free_rad_s(plant: Plant) -> np.ndarray:
    """Elastic Eq 25 roots at α = 0 of the plant's rotation-only Eq 24, ascending (rad/s)."""
    rot = plant.receiver_rotation(0.0)[0]
    M, K = assemble_free_free(plant.omega_tau, plant.omega_rho, plant.C_tau, plant.C_rho @ rot,
                              plant.inertia(0.0)[0])
    return free_free_eigen(M, K, 3, np.zeros(1)).omega_rad_s[0].real


def figure18_cases(ref: ModalSetRef, **options) -> list[Case]:
    """Uncompensated PD at every Figure 18 gain (and the two the text names); ``options``:
    further Case fields."""
    rows = [(k, ThesisRow(r, a, s)) for k, r, a, s in FIGURE18]
    rows += [(k, ThesisRow(None, None, s)) for k, s in FIGURE18_TEXT_ONLY]
    return [Case("18", ref, k, THESIS_TIME_CONSTANT_S, thesis=th, **options)
            for k, th in sorted(rows, key=lambda r: r[0])]


def figure19_cases(ref: ModalSetRef, **options) -> list[Case]:
    """The Figure 19 rows: three NMP notches at the plant's first three free-free modes."""
    omega = free_free_rad_s(build_plant(ref))[:N_NOTCHED_MODES]
    return [Case("19", ref, k, THESIS_TIME_CONSTANT_S, tuple(nmp_notch(float(w), zz, zp) for w in omega),
                 f"NMP notch ×{omega.size}", thesis=ThesisRow(r, a, "stable"), **options)
            for k, zz, zp, r, a in FIGURE19]


def figure20_cases(ref: ModalSetRef, **options) -> list[Case]:
    """The Figure 20 rows: one Eq 19 phase-lag filter (ω_p < ω_z) per row."""
    return [Case("20", ref, k, THESIS_TIME_CONSTANT_S, (lead_lag(float(wz), float(wp), float(zz), float(zp)),),
                 "phase lag", thesis=ThesisRow(r, a, "stable"), **options)
            for k, wz, wp, zz, zp, r, a in FIGURE20]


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
