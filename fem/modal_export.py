"""Turn a cantilever solution into the modal-data contract (fem → modal_data, one way)."""

from importlib.metadata import PackageNotFoundError, version

import numpy as np

from fem.checks import self_checks
from fem.modes import CantileverModes
from modal_data import DOF_NAMES, Coupling, ModalSet, ModeShapes, effective_mass_fraction


def _package_version() -> str:
    try:
        return version("brm")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "unknown"


def as_modal_set(res: CantileverModes, checks: dict | None = None) -> ModalSet:
    """The modal set of a cantilever solve, as written to disk.

    Parameters
    ----------
    res : :func:`fem.modes.cantilever_modes` result.
    checks : self-check records ``{name: {"value", "limit", "passed"}}`` (default: :func:`fem.checks.self_checks`).

    Returns
    -------
    ModalSet: frequencies (Hz), unit generalized masses, the Eq 13 coupling M_AE (kg^½, kg^½·m)
    and rigid mass M_AR (kg, kg·m, kg·m²) about A in the body frame, DOF order (tx, ty, tz, rx,
    ry, rz), effective masses, Φ_E and Φ_R at the nodes, self-checks and provenance."""
    model, body = res.model, res.model.body
    phi_e, phi_r = res.node_shapes()
    region = res.region.describe()
    return ModalSet(
        name=f"{body.name}.{model.family}",
        body=body.name,
        model=model.family,
        source="fem",
        frequencies_hz=res.frequencies_hz,
        generalized_mass=np.einsum("ik,ik->k", res.phi_E, res.part.M_II @ res.phi_E),
        generalized_stiffness=res.omega2.copy(),
        M_AE=res.M_AE,
        M_AR=res.M_AR,
        mode_types=res.mode_types,
        coupling=Coupling(point="A", coordinates=tuple(float(x) for x in res.point), frame="body", columns=DOF_NAMES),
        effective_mass_fraction=effective_mass_fraction(res.M_AE, res.M_AR),
        geometry={k: getattr(body, k) for k in ("inner_diameter", "outer_diameter", "length")},
        material={k: getattr(body, k) for k in ("youngs_modulus", "poisson_ratio", "density")},
        mesh={"family": model.family, "cell_type": model.mesh.cell_type, "level": model.level,
              "counts": dict(model.mesh.counts), "n_nodes": model.mesh.n_nodes,
              "n_elements": model.mesh.n_elements, "n_dof": model.n_dof,
              "n_free_dof": int(res.part.interior.size), "dofs_per_node": model.dofs_per_node},
        attachment={"region": region, "point_A": [float(x) for x in res.point],
                    "region_nodes": [int(n) for n in res.part.region_nodes],
                    "interface_dofs": [{"index": i, "dof": d, "node": "A"} for i, d in enumerate(DOF_NAMES)],
                    "coupling": "RBE2-like rigid link, exact constraint elimination; A clamped"},
        checks=checks if checks is not None else self_checks(res),
        provenance={"package": "brm", "version": _package_version(), "body": body.as_dict(),
                    "model": model.family, "mesh_level": model.level, "mesh_counts": dict(model.mesh.counts),
                    "attachment": region, "point_A": [float(x) for x in res.point],
                    "n_modes": res.n_modes, "factorization": res.factor_method},
        shapes=ModeShapes(points=model.mesh.points, cells=model.mesh.cells, cell_type=model.mesh.cell_type,
                          phi_E=phi_e, phi_R=phi_r),
    )


def fe_matrices(res: CantileverModes) -> dict:
    """The FE model behind ``res`` for ``modal_data.formats.export(..., fe_matrices=...)``: K, M
    (sparse, N/m and kg, the model's DOF order), node points (m), the attachment region's nodes
    (0-based), A (m) and the DOF per node."""
    model = res.model
    return {"K": model.K, "M": model.M, "points": model.mesh.points,
            "interface_nodes": [int(n) for n in res.part.region_nodes], "point_a": [float(x) for x in res.point],
            "dofs_per_node": model.dofs_per_node}
