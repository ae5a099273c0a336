"""FE rigid-elastic coupling against the thesis's Figure 14, and the physical bound.

Compared quantity: M_AEO = M_AE T (Eq 16) of the first five cantilever modes, rotation
columns (rx, ry, rz), about B* in {B} at α = 0 (kg^½·m; the thesis prints kg·m²).

Physical bound: for one body, Σ_k M_AEO,kᵀ M_AEO,k ≤ M_ARO (matrix inequality; with all
modes the sum is the interior part Φ_Rᵀ M_II Φ_R of M_ARO, Eq 13), hence for the rotation
block Σ_k M_AEO,k,rotᵀ M_AEO,k,rot ≤ M_ARO,rot. The reported number is the largest eigenvalue
of Σ · M_ARO,rot⁻¹ (solved as the symmetric pencil (Σ, M_ARO,rot)): ≤ 1 is physical. For the
spacecraft (both bodies' modes, the rigid block I_S = M_ARO,rot of the system) > 1 makes the
Eq 24 mass matrix indefinite. The thesis values use the Figure 11 closed-form inertia about B*.
"""

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from brm_dyn.errors import FreeFreeInputError, check
from brm_dyn.freefree.fe_case import fe_system
from brm_dyn.spacecraft.layout import BODIES, Layout
from brm_dyn.freefree.thesis_case import figure11_about_b_star
from brm_kernel.thesis import FIGURE14_M_AEO

N_COMPARED = 5


def bound_ratio(M_AEO_rot, M_ARO_rot) -> float:
    """Largest eigenvalue of (Σ_k M_AEO,kᵀ M_AEO,k) M_ARO_rot⁻¹; ≤ 1 is physical."""
    c = np.asarray(M_AEO_rot, dtype=float)
    return float(scipy.linalg.eigvalsh(c.T @ c, np.asarray(M_ARO_rot, dtype=float))[-1])


@dataclass(frozen=True)
class CouplingComparison:
    """FE and Figure 14 M_AEO (5 × 3, rotation columns, B*, α = 0) and the bound ratios."""

    fe_M_AEO: dict  # body -> (5, 3)
    thesis_M_AEO: np.ndarray  # (5, 3)
    row_norm_ratio: dict  # body -> (5,) ‖FE row k‖ / ‖Figure 14 row k‖
    fe_bound: dict  # "transmitter", "receiver", "spacecraft" -> float
    thesis_bound: dict  # same keys, Figure 14 with the Figure 11 inertia

    def report(self) -> str:
        lines = ["mode  Figure 14 (rx ry rz)            " + "".join(
            f"| {b} FE (rx ry rz)              ratio " for b in BODIES)]
        for k in range(self.thesis_M_AEO.shape[0]):
            row = f"{k + 1:>4}  " + " ".join(f"{v:9.2f}" for v in self.thesis_M_AEO[k]) + "  "
            for b in BODIES:
                row += "| " + " ".join(f"{v:9.2f}" for v in self.fe_M_AEO[b][k]) + f" {self.row_norm_ratio[b][k]:7.4f} "
            lines.append(row)
        lines.append("largest eigenvalue of Σ M_AEOᵀM_AEO · M_ARO,rot⁻¹ (≤ 1 physical):")
        for key in (*BODIES, "spacecraft"):
            lines.append(f"  {key:<12} FE {self.fe_bound[key]:10.4g}   thesis {self.thesis_bound[key]:10.4g}")
        return "\n".join(lines)


def thesis_bounds(layout: Layout | None = None) -> dict:
    """Bound ratios of Figure 14 against the Figure 11 inertia about B* (α = 0)."""
    I_tau, J_rho = figure11_about_b_star(layout)
    out = {"transmitter": bound_ratio(FIGURE14_M_AEO, I_tau), "receiver": bound_ratio(FIGURE14_M_AEO, J_rho)}
    out["spacecraft"] = bound_ratio(np.vstack([FIGURE14_M_AEO, FIGURE14_M_AEO]), I_tau + J_rho)
    return out


def compare_coupling(fe_sets: dict, layout: Layout | None = None,
                     thesis_layout: Layout | None = None) -> CouplingComparison:
    """The FE rigid-elastic coupling beside Figure 14, with the physical bound (module doc).

    Parameters
    ----------
    fe_sets : {"transmitter": ModalSet, "receiver": ModalSet}, FE sets about A (≥ 5 modes).
    layout : the layout of the FE sets (default: the packaged one).
    thesis_layout : the layout of the Figure 11 bodies for the thesis bounds (default TOML).

    Returns
    -------
    CouplingComparison: FE and Figure 14 M_AEO (first five modes, rotation columns rx, ry, rz,
    about B* in {B}, α = 0; kg^½·m, Figure 14 printed as kg·m²), row-norm ratios and bound ratios
    (≤ 1 physical) per body and for the spacecraft."""
    for b in BODIES:
        check(b in fe_sets and fe_sets[b].n_modes >= N_COMPARED, FreeFreeInputError,
              f"fe_sets[{b!r}].n_modes", getattr(fe_sets.get(b), "n_modes", None), f"≥ {N_COMPARED}")
    system, _, _, _ = fe_system(fe_sets, layout, [0.0], N_COMPARED)
    fe = {b: getattr(system, b).M_AEO[0, :, 3:] for b in BODIES}
    ratio = {b: np.linalg.norm(fe[b], axis=1) / np.linalg.norm(FIGURE14_M_AEO, axis=1) for b in BODIES}
    bound = {b: bound_ratio(fe[b], getattr(system, b).M_ARO[0, 3:, 3:]) for b in BODIES}
    bound["spacecraft"] = bound_ratio(np.vstack([fe[b] for b in BODIES]), system.M_ARO[0, 3:, 3:])
    return CouplingComparison(fe, FIGURE14_M_AEO.copy(), ratio, bound, thesis_bounds(thesis_layout))
