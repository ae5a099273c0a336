"""Cantilever modes of a body that differs from a solved one only in density: scaled, not solved.

K does not depend on the density ρ and every element family's consistent mass is linear in it
(ρ∫NᵀN dV, ρA and ρI on the beam, ρh and ρh³/12 on the shell), so with s = ρ_new / ρ_old on
the same mesh: M → s M, ω² → ω² / s, Φ_E → Φ_E / √s (still M-orthonormal), Φ_R unchanged
(rigid motions), M_AE → √s M_AE and M_AR → s M_AR (Eq 13). Pair orientation and the sign rule
are invariant under these positive scalings, so the result equals a direct solve to the
solver's tolerance (tests/fem/test_scaling.py states the tolerance).
"""

import dataclasses

import numpy as np

from fem.model import FEModel
from fem.modes import CantileverModes, cantilever_modes


def differs_only_in_density(a: FEModel, b: FEModel) -> bool:
    """True when ``a`` and ``b`` share family, mesh (points, cells, counts) and every body
    parameter except the name and density."""
    pa, pb = a.body.as_dict(), b.body.as_dict()
    for d in (pa, pb):
        d.pop("name"), d.pop("density")
    return (a.family == b.family and pa == pb and a.mesh.cell_type == b.mesh.cell_type
            and a.mesh.points.shape == b.mesh.points.shape and np.array_equal(a.mesh.points, b.mesh.points)
            and np.array_equal(a.mesh.cells, b.mesh.cells))


def density_scaled(res: CantileverModes, model: FEModel) -> CantileverModes:
    """``res`` (solved on another body) carried over to ``model``, which must differ from
    ``res.model`` only in density (:func:`differs_only_in_density`); see the module docstring."""
    if not differs_only_in_density(res.model, model):
        raise ValueError(f"{model.body.name} differs from {res.model.body.name} in more than density; "
                         "solve it directly")
    s = model.body.density / res.model.body.density
    p = res.part
    part = dataclasses.replace(p, M_II=p.M_II * s, M_IA=p.M_IA * s, M_AA=p.M_AA * s)
    return dataclasses.replace(res, model=model, part=part, omega2=res.omega2 / s, phi_E=res.phi_E / np.sqrt(s),
                               M_AE=res.M_AE * np.sqrt(s), M_AR=res.M_AR * s)


def cantilever_modes_shared(models: dict, region, n_modes: int) -> dict:
    """{key: CantileverModes} for the FE models ``models`` ({key: FEModel}): one solve per group
    of models that differ only in density, the others of the group scaled from it."""
    out, solved = {}, []
    for key, model in models.items():
        base = next((r for r in solved if differs_only_in_density(r.model, model)), None)
        if base is None:
            base = cantilever_modes(model, region, n_modes)
            solved.append(base)
        out[key] = base if base.model is model else density_scaled(base, model)
    return out

