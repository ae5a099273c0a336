"""Cantilever modes of a body that differs from a solved one only in its material scalars
(Young's modulus E and density ρ): scaled, not solved.

On the same mesh and Poisson ratio, every element family's stiffness is linear in E (the
hex20's D, the beam's EA, EI and GA, GJ with G = E / 2(1 + ν), the shell's membrane, bending
and shear moduli) and its consistent mass linear in ρ (ρ∫NᵀN dV, ρA and ρI on the beam, ρh and
ρh³/12 on the shell); the rigid attachment's elimination (RBE2) is linear too. So with
e = E_new / E_old and s = ρ_new / ρ_old: K → e K, M → s M, ω² → ω² e / s, Φ_E → Φ_E / √s
(still M-orthonormal), Φ_R unchanged (the constraint modes −K_II⁻¹K_IA do not see e), M_AE →
√s M_AE and M_AR → s M_AR (Eq 13). Pair orientation and the sign rule are invariant under these
positive scalings, so the result equals a direct solve to the solver's tolerance
(tests/fem/test_scaling.py states the tolerance). An elastic attachment
(:class:`fem.attachment.ElasticPatch`) adds springs that do not scale with E, so only the
density is scaled there (:func:`material_scaled` refuses e ≠ 1).
"""

import dataclasses

import numpy as np

from fem.attachment import ElasticPatch
from fem.model import FEModel
from fem.modes import CantileverModes, cantilever_modes

MATERIAL_SCALARS = ("youngs_modulus", "density")


def scaled_modal_quantities(omega2, M_AE, M_AR, stiffness_ratio: float = 1.0, density_ratio: float = 1.0):
    """(ω², M_AE, M_AR) of the same mesh with E × ``stiffness_ratio`` and ρ × ``density_ratio``
    (module docstring): ω² × e / s (1/s²), M_AE × √s (kg^½, kg^½·m), M_AR × s (kg, kg·m, kg·m²)."""
    e, s = float(stiffness_ratio), float(density_ratio)
    return np.asarray(omega2) * (e / s), np.asarray(M_AE) * np.sqrt(s), np.asarray(M_AR) * s


def differs_only_in(a: FEModel, b: FEModel, scalars=("density",)) -> bool:
    """True when ``a`` and ``b`` share family, mesh (points, cells, counts) and every body
    parameter except the name and the body parameters ``scalars`` (of MATERIAL_SCALARS)."""
    pa, pb = a.body.as_dict(), b.body.as_dict()
    for d in (pa, pb):
        for key in ("name", *scalars):
            d.pop(key)
    return (a.family == b.family and pa == pb and a.mesh.cell_type == b.mesh.cell_type
            and a.mesh.points.shape == b.mesh.points.shape and np.array_equal(a.mesh.points, b.mesh.points)
            and np.array_equal(a.mesh.cells, b.mesh.cells))


def differs_only_in_density(a: FEModel, b: FEModel) -> bool:
    """:func:`differs_only_in` for the density alone."""
    return differs_only_in(a, b, ("density",))


def material_scaled(res: CantileverModes, model: FEModel) -> CantileverModes:
    """``res`` (solved on another body) carried over to ``model``, which must differ from
    ``res.model`` only in E and ρ (:func:`differs_only_in`), and in ρ only where the attachment
    is elastic; see the module docstring."""
    if not differs_only_in(res.model, model, MATERIAL_SCALARS):
        raise ValueError(f"{model.body.name} differs from {res.model.body.name} in more than E and density; "
                         "solve it directly")
    e = model.body.youngs_modulus / res.model.body.youngs_modulus
    if e != 1.0 and isinstance(res.region, ElasticPatch):
        raise ValueError(f"{model.body.name}: E differs and the attachment is elastic (its springs do not scale "
                         "with E); solve it directly")
    s = model.body.density / res.model.body.density
    p = res.part
    part = dataclasses.replace(p, K_II=p.K_II * e, K_IA=p.K_IA * e, K_AA=p.K_AA * e,
                               M_II=p.M_II * s, M_IA=p.M_IA * s, M_AA=p.M_AA * s)
    omega2, m_ae, m_ar = scaled_modal_quantities(res.omega2, res.M_AE, res.M_AR, e, s)
    return dataclasses.replace(res, model=model, part=part, omega2=omega2, phi_E=res.phi_E / np.sqrt(s),
                               M_AE=m_ae, M_AR=m_ar)


def density_scaled(res: CantileverModes, model: FEModel) -> CantileverModes:
    """:func:`material_scaled` for a ``model`` that differs from ``res.model`` only in density."""
    if not differs_only_in_density(res.model, model):
        raise ValueError(f"{model.body.name} differs from {res.model.body.name} in more than density; "
                         "solve it directly")
    return material_scaled(res, model)


def density_scaled_model(model: FEModel, body, mesh) -> FEModel | None:
    """``model`` carried over to ``body`` on ``mesh``: K as it is and M × ρ_body / ρ_model (the
    consistent mass is linear in ρ, module docstring), or None where ``body`` and ``mesh``
    differ from the model's in more than the density (and the name): assemble that one."""
    scaled = dataclasses.replace(model, body=body, mesh=mesh, M=model.M * (body.density / model.body.density))
    return scaled if differs_only_in_density(model, scaled) else None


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
