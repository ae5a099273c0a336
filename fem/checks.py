"""The FE self-checks of a cantilever solution (Standards: identities that could fail).

Each check returns ``{"value", "limit", "passed"}``; the pipeline writes them to the modal
set's ``checks`` and to ``checks.csv``, and exits 1 if one fails.
"""

import numpy as np

from fem.model import element_family, rigid_body_field
from fem.modes import CantileverModes

ORTHONORMALITY_TOL = 1e-10
RESIDUAL_TOL = 1e-8
RIGID_CONSTRAINT_MODE_TOL = 1e-8


def check_record(value: float, limit: float) -> dict:
    """A self-check in the project's form {value, limit, passed}: passed when value < limit."""
    return {"value": float(value), "limit": float(limit), "passed": bool(value < limit)}


def self_checks(res: CantileverModes) -> dict:
    """Orthonormality, eigen residuals, Φ_R = rigid motion about A, M_AR vs exact geometry (to
    the family's ``rigid_mass_rtol``, :class:`fem.model.ElementFamily`)."""
    p = res.part
    phi = res.phi_E
    mphi, kphi = p.M_II @ phi, p.K_II @ phi
    gram = phi.T @ mphi
    resid = np.linalg.norm(kphi - mphi * res.omega2, axis=0) / np.linalg.norm(kphi, axis=0)
    g_int = rigid_body_field(res.model.mesh.points, res.model.dofs_per_node, res.point)[p.interior]
    exact = res.model.body.rigid_mass_about(res.point)
    return {
        "orthonormality_max_abs": check_record(np.abs(gram - np.eye(res.n_modes)).max(), ORTHONORMALITY_TOL),
        "eigen_residual_max_rel": check_record(resid.max(), RESIDUAL_TOL),
        "constraint_modes_rigid_rel": check_record(np.linalg.norm(res.phi_R - g_int) / np.linalg.norm(g_int),
                                             RIGID_CONSTRAINT_MODE_TOL),
        "M_AR_vs_geometry_rel": check_record(np.linalg.norm(res.M_AR - exact) / np.linalg.norm(exact),
                                       element_family(res.model.family).rigid_mass_rtol),
    }
