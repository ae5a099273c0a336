"""fem.model.model_size: the DOF count from the division counts alone equals the built mesh's
(what the configuration checks before any FE work), for every family."""

import pytest

from fem.body import preset
from fem.model import FAMILIES, build_mesh, model_size
from fem.errors import FEInputError


@pytest.mark.parametrize("family, counts, dofs_per_node", [
    ("beam", {"n_elements": 7}, 6), ("shell", {"n_theta": 5, "n_z": 2}, 6), ("shell", {"n_theta": 8, "n_z": 3}, 6),
    ("solid", {"n_theta": 5, "n_r": 1, "n_z": 2}, 3), ("solid", {"n_theta": 8, "n_r": 2, "n_z": 3}, 3),
])
def test_dof_count_without_building_matches_the_mesh(family, counts, dofs_per_node):
    n_dof, n_bytes = model_size(family, "coarse", **counts)
    assert n_dof == build_mesh(preset("transmitter"), family, "coarse", **counts).n_nodes * dofs_per_node
    assert n_bytes > n_dof


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_unknown_count_is_refused(family):
    with pytest.raises(FEInputError, match="mesh count"):
        model_size(family, "coarse", n_bogus=3)
