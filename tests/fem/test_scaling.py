"""fem.scaling: the receiver's cantilever modes scaled from the transmitter's against a direct solve."""

import dataclasses

import numpy as np
import pytest

from fem.body import receiver, transmitter
from fem.model import build_model
from fem.modes import cantilever_modes
from fem.scaling import (MATERIAL_SCALARS, cantilever_modes_shared, density_scaled, density_scaled_model,
                         differs_only_in, differs_only_in_density, material_scaled)

COUNTS = {"n_theta": 8, "n_r": 1, "n_z": 3}
# Tolerance of the scaled result against a direct solve: frequencies to 1e-10 relative, shapes
# and couplings to 1e-7 of their largest entry (block Lanczos residual 1e-10, pair orientation).
FREQ_RTOL, SHAPE_RTOL = 1e-10, 1e-7


@pytest.fixture(scope="module")
def models():
    return {b: build_model(f(), "solid", **COUNTS) for b, f in (("transmitter", transmitter), ("receiver", receiver))}


def test_scaled_equals_direct_solve(models):
    direct = cantilever_modes(models["receiver"], n_modes=12)
    scaled = density_scaled(cantilever_modes(models["transmitter"], n_modes=12), models["receiver"])
    np.testing.assert_allclose(scaled.omega2, direct.omega2, rtol=FREQ_RTOL)
    for name in ("phi_E", "M_AE", "M_AR", "phi_R"):
        a, b = getattr(scaled, name), getattr(direct, name)
        assert np.abs(a - b).max() <= SHAPE_RTOL * np.abs(b).max(), name
    assert scaled.mode_types == direct.mode_types
    gram = scaled.phi_E.T @ (direct.part.M_II @ scaled.phi_E)
    assert np.abs(gram - np.eye(12)).max() < 1e-10


def test_shared_solve_only_where_density_is_the_only_difference(models):
    res = cantilever_modes_shared(models, None, 6)
    assert res["transmitter"].model is models["transmitter"] and res["receiver"].model is models["receiver"]
    stiffer = dataclasses.replace(receiver(), youngs_modulus=2.0e8)
    other = build_model(stiffer, "solid", **COUNTS)
    assert not differs_only_in_density(models["transmitter"], other)
    assert not differs_only_in_density(models["transmitter"], build_model(receiver(), "solid", n_theta=9, n_r=1, n_z=3))
    with pytest.raises(ValueError, match="more than density"):
        density_scaled(res["transmitter"], other)
    direct = cantilever_modes_shared({"t": models["transmitter"], "s": other}, None, 6)
    np.testing.assert_allclose(direct["s"].omega2 / res["receiver"].omega2, 2.0 * 100.01 / 100.01, rtol=1e-9)


@pytest.mark.parametrize("family, counts", [("beam", {"n_elements": 6}), ("shell", {"n_theta": 8, "n_z": 3}),
                                            ("solid", COUNTS)])
def test_material_scaled_equals_direct_solve(family, counts):
    """E × 1.3 and ρ × 0.8 on the same mesh: ω² × 1.3 / 0.8, M_AE × √0.8, M_AR × 0.8, exactly
    as a direct solve of the changed body (the E half of the module docstring, every family)."""
    base = transmitter()
    changed = dataclasses.replace(base, youngs_modulus=1.3 * base.youngs_modulus, density=0.8 * base.density)
    direct = cantilever_modes(build_model(changed, family, **counts), n_modes=8)
    scaled = material_scaled(cantilever_modes(build_model(base, family, **counts), n_modes=8), direct.model)
    np.testing.assert_allclose(scaled.omega2, direct.omega2, rtol=FREQ_RTOL)
    for name in ("phi_E", "M_AE", "M_AR", "phi_R"):
        a, b = getattr(scaled, name), getattr(direct, name)
        assert np.abs(a - b).max() <= SHAPE_RTOL * np.abs(b).max(), name
    assert scaled.mode_types == direct.mode_types
    assert not differs_only_in(scaled.model, build_model(dataclasses.replace(changed, poisson_ratio=0.2), family,
                                                         **counts), MATERIAL_SCALARS)


@pytest.mark.parametrize("family", ["beam", "shell", "solid"])
def test_density_scaled_model_is_the_assembled_model(family):
    """The receiver's model scaled from the transmitter's: K equal, M equal to round-off, to the
    receiver assembled; a body that differs in more than density gets None (assembled instead)."""
    t, r = build_model(transmitter(), family, "coarse"), build_model(receiver(), family, "coarse")
    scaled = density_scaled_model(t, r.body, r.mesh)
    assert (scaled.K != r.K).nnz == 0 and scaled.body == r.body and scaled.level == r.level
    assert abs(scaled.M - r.M).max() <= 1e-15 * abs(r.M).max()
    longer = build_model(dataclasses.replace(receiver(), length=3.0), family, "coarse")
    assert density_scaled_model(t, longer.body, longer.mesh) is None
