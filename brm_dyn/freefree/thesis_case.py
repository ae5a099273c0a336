"""The thesis case (section V.C.2–3, Eq 24–25, Figure 17) from ``brm_kernel.thesis``.

Inputs: five modes per body (Figure 17 single-body ω, rad/s), the Figure 14 coupling M_AEO
(5 × 3, rotation columns rx ry rz, about B* in {B}, kg·m² as printed), used for *both*
bodies and for every α exactly as the thesis states (M_AEO = M_ρEO = M_τEO). The rigid block
of Eq 24 is the 3 × 3 rotational inertia I_S(α) of the spacecraft about B* (II.B.1) from the
Figure 11 geometry (closed-form hollow cylinders of the printed masses) and a layout (the
thesis's spacing is not given: default 3.0 m, see ``thesis_sensitivity``). The Eq 24 problem
is 13 × 13 (10 modal coordinates + 3 rotations).

Why Figure 17 has three "0" rows: Figure 14 implies an effective modal inertia
Σ_b Σ_k M_AEO,kᵀ M_AEO,k ≈ 2 × diag(5.2e7, 3.0e7, 1.7e7) kg·m² (≈ 1e8), four orders of
magnitude above the bodies' own inertia (I_S ≈ 6e3–1.2e4 kg·m²). A physical coupling obeys
Σ_k M_AEO,kᵀ M_AEO,k ≤ M_ARO (the modal effective masses cannot exceed the body's rigid mass),
so with Figure 14 the Eq 24 mass matrix is indefinite: it has three negative eigenvalues
(≈ −6e3 kg·m²) and Eq 25 has three roots λ < 0, i.e. imaginary ω ≈ 0.05–0.2 i rad/s — the
thesis's "0" rows (besides the three exact rigid-body zeros, which Figure 17 omits). The seven
real roots are set by the elastic block alone to first order: the Schur complement
1 − A I_S⁻¹ Aᵀ is dominated by A I_S⁻¹ Aᵀ, whose scale cancels in the real roots, so scaling
I_S by 0.1…10, or the centre distance 2.5…6 m, moves them by < 3e-3 rad/s
(``thesis_sensitivity``); the imaginary roots scale as √(I_S) instead.
"""

from dataclasses import dataclass

import numpy as np

from brm_dyn.freefree.eigen import FreeFreeResult, assemble_free_free, default_alpha_grid, free_free_eigen
from brm_dyn.spacecraft.inertia import RigidBody, hollow_cylinder, spacecraft_inertia
from brm_dyn.spacecraft.layout import BODIES, Layout, load_layout, side_by_side_layout
from brm_dyn.spacecraft.transforms import transform_to_body
from brm_kernel.thesis import FIGURE11
from modal_data.thesis_sets import thesis_modal_sets

N_RIGID_ROTATION_ONLY = 3


def figure11_rigid_bodies() -> dict:
    """{body: RigidBody about the base centre}: closed-form hollow cylinders of the printed
    Figure 11 masses and geometry."""
    return {b: hollow_cylinder(FIGURE11[b].mass_kg, FIGURE11[b].inner_diameter_m, FIGURE11[b].outer_diameter_m,
                               FIGURE11[b].length_m) for b in BODIES}


def figure11_about_b_star(layout: Layout | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(I_τ*, J′_ρ), kg·m²: the rotation blocks of M_ARO (Eq 16–18) at α = 0 about B* of the
    Figure 11 bodies in ``layout`` (default layout), whose centres of mass it checks."""
    layout = load_layout() if layout is None else layout
    rigid = figure11_rigid_bodies()
    layout.check_centre_of_mass(rigid)
    zero = {b: np.zeros((1, 6)) for b in BODIES}
    system = transform_to_body(layout, {b: rigid[b].rigid_mass_about_reference() for b in BODIES}, zero, [0.0])
    return system.transmitter.M_ARO[0, 3:, 3:], system.receiver.M_ARO[0, 3:, 3:]


def figure11_layout(spacing_m: float = 3.0) -> Layout:
    """Side-by-side layout (both CMs on t1, ``spacing_m`` apart, B* at the origin) for the
    Figure 11 masses."""
    rb = figure11_rigid_bodies()
    return side_by_side_layout({b: rb[b].mass_kg for b in BODIES},
                               {b: rb[b].cm_offset_m for b in BODIES}, spacing_m)


def thesis_matrices(alpha=None, *, layout: Layout | None = None, inertia_scale: float = 1.0,
                    with_coupling: bool = True, sets: dict | None = None):
    """Eq 24's (M, K), (n_α, 13, 13), for the thesis case.

    ``sets``: {body: thesis ModalSet} (e.g. read back from ``thesis.json``; default
    ``brm_kernel.thesis.thesis_modal_sets()``).
    ``inertia_scale`` multiplies I_S (sensitivity); ``with_coupling=False`` zeroes M_AEO (the
    "without coupling" column)."""
    alpha = default_alpha_grid() if alpha is None else np.atleast_1d(np.asarray(alpha, float))
    layout = load_layout() if layout is None else layout
    rigid: dict[str, RigidBody] = figure11_rigid_bodies()
    layout.check_centre_of_mass(rigid)
    I_S = inertia_scale * spacecraft_inertia(layout, rigid, alpha).I_S
    sets = thesis_modal_sets() if sets is None else sets
    c_tau = sets["transmitter"].M_AE * float(with_coupling)
    c_rho = sets["receiver"].M_AE * float(with_coupling)
    return assemble_free_free(sets["transmitter"].omega_rad_s, sets["receiver"].omega_rad_s,
                              c_tau, c_rho, I_S)


def thesis_free_free(alpha=None, **kwargs) -> FreeFreeResult:
    """Eq 25 for the thesis case (Figure 17).

    Parameters
    ----------
    alpha : gimbal angles (rad) (default 181 on [0, π]).
    **kwargs : as :func:`thesis_matrices` (layout, inertia_scale, with_coupling).

    Returns
    -------
    FreeFreeResult; rigid modes: the 3 rotations at B*. Without coupling the ten single-body
    ω of Figure 17 come back:

    >>> r = thesis_free_free([0.0], with_coupling=False)
    >>> [round(float(w), 4) for w in r.real_omega_rad_s()[0][:3]]
    [5.3949, 6.4756, 8.2272]
    """
    alpha = default_alpha_grid() if alpha is None else np.atleast_1d(np.asarray(alpha, float))
    M, K = thesis_matrices(alpha, **kwargs)
    return free_free_eigen(M, K, N_RIGID_ROTATION_ONLY, alpha)


@dataclass(frozen=True)
class ThesisSensitivity:
    """The seven real roots (rad/s, α = 0) against the rigid inertia used."""

    cases: tuple  # labels
    real_roots_rad_s: np.ndarray  # (n_cases, 7)
    imaginary_roots_rad_s: np.ndarray  # (n_cases, 3), |ω| of the imaginary roots
    max_change_rad_s: float  # max over cases and roots of |ω − ω(reference case)|

    def report(self) -> str:
        lines = ["case                     seven real roots (rad/s)                          "
                 "imaginary |ω| (rad/s)"]
        for label, re, im in zip(self.cases, self.real_roots_rad_s, self.imaginary_roots_rad_s):
            lines.append(f"{label:<24} " + " ".join(f"{v:7.3f}" for v in re) + "   "
                         + " ".join(f"{v:.3f}i" for v in im))
        lines.append(f"max change of the seven against the first case: {self.max_change_rad_s:.4f} rad/s")
        return "\n".join(lines)


def thesis_sensitivity(scales=(1.0, 0.1, 10.0), spacings_m=(2.5, 4.0, 6.0)) -> ThesisSensitivity:
    """Seven real roots at α = 0 for I_S × ``scales`` (default layout) and for side-by-side
    layouts with other centre distances ``spacings_m`` (m). The first case is the reference."""
    results, labels = [], []
    for s in scales:
        results.append(thesis_free_free([0.0], inertia_scale=s))
        labels.append(f"I_S x {s:g}")
    for d in spacings_m:
        results.append(thesis_free_free([0.0], layout=figure11_layout(d)))
        labels.append(f"spacing {d:g} m")
    real = np.array([r.omega_rad_s[0][~r.unstable[0]].real for r in results])
    imag = np.array([r.omega_rad_s[0][r.unstable[0]].imag for r in results])
    return ThesisSensitivity(tuple(labels), real, imag, float(np.max(np.abs(real - real[0]))))
