"""Figure 11 bodies: input validation and the exact rigid mass (parallel-axis theorem)."""

import numpy as np
import pytest
import trimesh

from fem.body import HollowCylinder, preset, transmitter
from fem.errors import FEInputError

GOOD = dict(name="t", inner_diameter=1.573, outer_diameter=2.36, length=4.0, youngs_modulus=1e8,
            poisson_ratio=0.3, density=233.23)


@pytest.mark.parametrize("field, value, match", [
    ("inner_diameter", 2.36, "outer_diameter"), ("inner_diameter", 3.0, "outer_diameter"),
    ("inner_diameter", -0.1, "inner_diameter"), ("length", 0.0, "length"), ("length", -4.0, "length"),
    ("youngs_modulus", 0.0, "youngs_modulus"), ("density", -1.0, "density"),
    ("poisson_ratio", 0.5, "poisson_ratio"), ("poisson_ratio", -1.0, "poisson_ratio"),
    ("density", float("nan"), "density"),
])
def test_bad_parameters_name_the_field_and_range(field, value, match):
    with pytest.raises(FEInputError, match=match) as e:
        HollowCylinder(**{**GOOD, field: value})
    assert "is not allowed; allowed:" in str(e.value)


def test_unknown_preset():
    with pytest.raises(FEInputError, match="body"):
        preset("mirror")


def test_rigid_mass_parallel_axis_and_trimesh():
    body = transmitter()
    tube = trimesh.creation.annulus(r_min=body.ri, r_max=body.ro, height=body.length, sections=4096)
    tube.apply_translation([0.0, 0.0, body.length / 2])  # base face at z = 0
    tube.density = body.density
    assert tube.mass == pytest.approx(body.mass, rel=1e-6)
    a = np.array([0.3, -0.2, 0.1])
    m = body.rigid_mass_about(a)
    # trimesh's moment of inertia is about the centre of mass; shift it to A by parallel axis
    c = tube.center_mass - a
    inertia_a = tube.moment_inertia + tube.mass * (c @ c * np.eye(3) - np.outer(c, c))
    assert np.allclose(m[3:, 3:], inertia_a, rtol=1e-5)
    assert np.allclose(m[:3, :3], body.mass * np.eye(3))
    # first moments: m S(c) with S(c) v = c × v
    assert np.allclose(m[3:, :3] @ np.array([1.0, 0.0, 0.0]), body.mass * np.cross(c, [1.0, 0.0, 0.0]), rtol=1e-5)
    assert np.allclose(m, m.T) and np.linalg.eigvalsh(m).min() > 0
