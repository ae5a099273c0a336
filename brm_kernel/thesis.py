"""The thesis's own numbers: the Figure 11 body parameters and the Figures 12–14 and 17–20 tables
(as modal sets: ``modal_data.thesis_sets``).

These are *inputs quoted from the thesis*, not results: the single-body frequencies of
Figure 17 (rad/s; the Figure 13 Hz values × 2π, i.e. NASTRAN ÷ 10) and the Figure 14
rigid-elastic coupling M_AEO, which the thesis chose by hand and used for *both* bodies.
Figure 14 is given in the system body frame {B} (t-axes) at the system centre of mass B*,
rotation columns only (rx, ry, rz), in kg·m² as printed (the thesis's unit; with unit modal
mass it is kg^½·m). No rigid mass M_AR is given: the thesis built M_ARO from the geometry.
"""

from dataclasses import dataclass

import numpy as np



@dataclass(frozen=True)
class TelescopeParameters:
    """One column of Figure 11 ("Flexible Body Parameters from Geometry in PATRAN"), SI units,
    as printed. The printed mass is not exactly the annulus volume × density; our FE bodies use
    the geometry and density, the thesis case's rigid inertia (brm_dyn) uses the mass."""

    inner_diameter_m: float
    outer_diameter_m: float
    length_m: float
    mass_kg: float
    density_kg_m3: float
    youngs_modulus_pa: float
    poisson_ratio: float


FIGURE11 = {
    "transmitter": TelescopeParameters(1.573, 2.360, 4.000, 2267.6, 233.23, 1.0e8, 0.3),
    "receiver": TelescopeParameters(1.573, 2.360, 4.000, 972.36, 100.01, 1.0e8, 0.3),
}

# Figure 17, "List of Single Body Modes" (rad/s), split by body: the transmitter's are
# 2π × Figure 13 transmitter column (0.86, 1.03, 1.67, 1.85, 2.76 Hz), the receiver's the rest.
FIGURE17_SINGLE_BODY_RAD_S = {
    "transmitter": (5.3949, 6.4756, 10.5144, 11.637, 17.3696),
    "receiver": (8.2272, 9.8752, 16.0343, 17.7463, 26.4884),
}
# Figure 17, "with coupling" column (rad/s); the three "0" rows are not rigid modes (see brm_dyn).
FIGURE17_WITH_COUPLING_RAD_S = (6.947, 8.349, 11.374, 13.737, 17.299, 17.426, 26.411)
FIGURE17_ZERO_ROWS = 3

# Figure 14: M_AEO = diag(coupling factors 7000, 5425, 3850, 2275, 700) · unit coupling vectors,
# as printed (kg·m²); the factors are the row norms.
FIGURE14_M_AEO = np.array([
    [7000.0, 0.0, 0.0],
    [0.0, 5425.0, 0.0],
    [0.0, 0.0, 3850.0],
    [1608.67, 0.0, 1608.67],
    [494.975, 494.975, 0.0],
])
# Section V.C.1.c: modes 1, 2 bend about x and y, mode 3 twists about z, 4 and 5 combine them.
FIGURE14_MODE_TYPES = ("bending_t1", "bending_t2", "torsion", "combined", "combined")

# Figure 12 (NASTRAN, Hz) and Figure 13 (used in simulation, Hz), ten modes per body.
FIGURE12_NASTRAN_HZ = {
    "transmitter": (8.59, 10.31, 16.73, 18.52, 27.64, 39.58, 47.99, 49.67, 51.92, 67.57),
    "receiver": (13.09, 15.72, 25.52, 28.24, 42.16, 60.35, 73.18, 75.75, 79.18, 103.04),
}
FIGURE13_SIMULATION_HZ = {
    "transmitter": (0.86, 1.03, 1.67, 1.85, 2.76, 3.96, 4.80, 4.97, 5.19, 6.76),
    "receiver": (1.31, 1.57, 2.55, 2.82, 4.22, 6.04, 7.32, 7.58, 7.92, 10.30),
}
# Figure 18 (uncompensated PD, τ = 0.01 s, Eq 10 command, 10 nrad initial error), as printed:
# gain K (N·m), "Max Rate Error at 20 seconds" (rad/s), "Angle Error at 20 seconds" (rad).
# The thesis prints one significant digit; 0 means below what its angle measure resolves.
FIGURE18_GAIN = (5.0e3, 2.0e4, 8.0e4, 3.2e5, 1.28e6, 5.12e6, 2.048e7, 5.03e7, 5.04e7, 9.36e7)
FIGURE18_RATE_ERROR_RAD_S = (5e-6, 1e-6, 3e-7, 1e-7, 2e-8, 5e-9, 1e-9, 5e-10, 5e-4, 7e-4)
FIGURE18_ANGLE_ERROR_RAD = (3e-5, 8e-6, 2e-6, 3e-7, 0.0, 0.0, 0.0, 0.0, 4e-4, 6e-4)
FIGURE18_N_STABLE = 8  # the first eight rows; 50.3e6 is "the highest stable gain"
# Section V.D: the gains at which the first, second and third axis went unstable (N·m).
THESIS_AXIS_INSTABILITY_GAINS = (50.4e6, 85.7e6, 93.6e6)
# Figure 28's caption: a gain the text calls obviously unstable, with no Figure 18 row (N·m).
FIGURE28_GAIN = 81.92e6
# Figure 19 (three non-minimum-phase notches "at the first three modes", τ = 0.01 s), as printed:
# (gain N·m, ζ_z, ζ_p, max rate error at 20 s rad/s, angle error at 20 s rad), every row stable.
FIGURE19_ROWS = ((51e6, -1e-5, 1.0, 5e-8, 0.0), (60e6, -1e-5, 0.7, 4e-7, 0.0), (55e6, -1e-5, 0.7, 3e-7, 0.0))
# Figure 20 (one phase-lag filter, Eq 19 with ω_p < ω_z, τ = 0.01 s), as printed: (gain N·m,
# ω_z rad/s, ω_p rad/s, ζ_z, ζ_p, max rate error at 20 s rad/s, angle error at 20 s rad), all stable.
FIGURE20_ROWS = (
    (51e6, 14, 6, 1, 1.5, 5e-10, 0.0), (60e6, 14, 6, 1, 1.5, 4e-10, 0.0), (86e6, 14, 6, 1, 1.5, 3e-10, 0.0),
    (95e6, 14, 6, 1, 1.5, 3e-10, 0.0), (105e6, 14, 6, 1, 1.5, 3e-10, 0.0), (115e6, 14, 6, 1, 1.5, 2e-10, 0.0),
    (125e6, 14, 6, 1, 1.5, 2e-10, 0.0), (140e6, 14, 6, 1, 1.5, 1.8e-10, 0.0), (160e6, 14, 6, 1, 1.5, 1.5e-10, 0.0),
    (258e6, 14, 6, 1, 1.5, 1e-10, 0.0), (258e6, 20, 6, 0.3, 0.33, 1.2e-10, 0.0), (258e6, 20, 6, 0.3, 0.35, 1.2e-10, 0.0),
    (258e6, 20, 6, 0.2, 0.21, 1.2e-10, 0.0), (500e6, 20, 6, 0.2, 0.21, 5e-11, 0.0))
