"""The thesis's modal data as modal sets (``source: thesis``): Figure 17 single-body ω and the
Figure 14 coupling M_AEO at B* in {B}, the numbers quoted in ``brm_kernel.thesis``."""

import numpy as np

from brm_kernel.errors import require
from brm_kernel.thesis import FIGURE14_M_AEO, FIGURE14_MODE_TYPES, FIGURE17_SINGLE_BODY_RAD_S
from modal_data.modal_set import Coupling, ModalSet

THESIS_DESCRIPTION = ("The thesis's own modal data: five modes per body with the single-body omega of Figure 17 "
                      "(rad/s) and the Figure 14 coupling M_AEO shared by both bodies, rotations only, about B* "
                      "in {B}. Quoted inputs, not results.")



def thesis_modal_set(body: str) -> ModalSet:
    """The thesis modal set of one body: five modes, Figure 17 ω, Figure 14 coupling at B*."""
    require(body in FIGURE17_SINGLE_BODY_RAD_S, "body", body, f"one of {sorted(FIGURE17_SINGLE_BODY_RAD_S)}")
    omega = np.array(FIGURE17_SINGLE_BODY_RAD_S[body])
    return ModalSet(
        name=f"{body}.thesis",
        body=body,
        model="thesis",
        source="thesis",
        frequencies_hz=omega / (2.0 * np.pi),
        generalized_mass=np.ones(omega.size),
        generalized_stiffness=omega**2,
        M_AE=FIGURE14_M_AEO.copy(),
        M_AR=None,
        mode_types=FIGURE14_MODE_TYPES,
        coupling=Coupling(point="B*", coordinates=(0.0, 0.0, 0.0), frame="B", columns=("rx", "ry", "rz")),
        provenance={"source": "thesis Figure 17 (single-body ω, rad/s) and Figure 14 (M_AEO, kg·m²)"},
    )


def thesis_modal_sets() -> dict:
    """Both bodies' thesis sets, keyed by body name."""
    return {b: thesis_modal_set(b) for b in FIGURE17_SINGLE_BODY_RAD_S}
