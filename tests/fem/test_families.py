"""The element-family registry: a toy family registered here (a renamed copy of the beam, and of
the shell) reaches the model builder, the self-checks, the elastic attachment, the modal set and
its validator (which checks the set's mesh.dofs_per_node, not the family's name) and the main
job's ``--models`` choices, touching no other file."""

import dataclasses
import json

import numpy as np
import pytest

from brm.__main__ import main
from brm.report.config import ConfigError, RunConfig, parse_models
from fem.attachment import ElasticPatch, SidePatch, wall_springs
from fem.body import preset
from fem.checks import self_checks
from fem.errors import FEInputError
from fem.modal_export import as_modal_set
from fem.model import FAMILIES, build_model, family_names, register_family, unregister_family
from fem.modes import cantilever_modes
from modal_data import write_modal_set
from modal_data.validate import validate


@pytest.fixture
def rod():
    family = register_family(dataclasses.replace(FAMILIES["beam"], name="rod"))
    yield family
    unregister_family("rod")


def test_the_builtin_families_in_order():
    assert family_names() == ("beam", "shell", "solid")
    assert [FAMILIES[f].wall_faces is None for f in family_names()] == [True, False, False]


def test_a_registered_family_is_solved_checked_written_and_validated_by_its_dofs_per_node(rod, tmp_path):
    model = build_model(preset("transmitter"), "rod", "coarse")
    res = cantilever_modes(model, n_modes=5)
    beam = cantilever_modes(build_model(preset("transmitter"), "beam", "coarse"), n_modes=5)
    np.testing.assert_array_equal(res.frequencies_hz, beam.frequencies_hz)
    path = write_modal_set(tmp_path, as_modal_set(res))
    assert path.name == "transmitter.rod.json" and validate(path) == []
    doc = json.loads(path.read_text(encoding="utf-8"))
    assert doc["model"] == doc["mesh"]["family"] == "rod" and doc["mesh"]["dofs_per_node"] == 6
    doc["mesh"]["dofs_per_node"] = 3  # the shapes hold 6 components per node: refused by the data
    path.write_text(json.dumps(doc), encoding="utf-8")
    errors = {f.key: f.reason for f in validate(path) if f.severity == "error"}
    assert "mesh.dofs_per_node 3 of model 'rod'" in errors["phi_E"]


def test_a_registered_family_carries_its_rigid_mass_tolerance(rod):
    res = cantilever_modes(build_model(preset("transmitter"), "rod", "coarse"), n_modes=5)
    assert self_checks(res)["M_AR_vs_geometry_rel"]["limit"] == 1e-9  # the beam's, copied
    FAMILIES["rod"] = dataclasses.replace(rod, rigid_mass_rtol=0.0)
    assert self_checks(res)["M_AR_vs_geometry_rel"]["passed"] is False


def test_a_registered_family_carries_its_wall(rod):
    body = preset("transmitter")
    patch = ElasticPatch(SidePatch(2.0, 1.0, 90.0), 1e6)
    with pytest.raises(FEInputError, match=r"on the rod model; allowed: a model with a wall \(shell, solid\)"):
        wall_springs(build_model(body, "rod", "coarse"), patch)
    register_family(dataclasses.replace(FAMILIES["shell"], name="tube"))
    try:
        tube = wall_springs(build_model(body, "tube", "coarse"), patch)
        assert (tube != wall_springs(build_model(body, "shell", "coarse"), patch)).nnz == 0
    finally:
        unregister_family("tube")


def test_a_registered_family_reaches_the_models_option(rod, capsys):
    assert parse_models("rod,beam") == ("beam", "rod") and RunConfig().models == ("beam", "shell", "solid", "rod")
    with pytest.raises(ConfigError, match=r"allowed: a non-empty list of distinct models from \[.*'solid', 'rod'\]"):
        parse_models("beam,bar")
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    assert "beam,shell,solid,rod" in capsys.readouterr().out


@pytest.mark.parametrize("change, why", [
    ({"name": "beam"}, "taken"), ({"name": "a.b"}, "unusable"), ({"name": "rod2", "dofs_per_node": 4}, "allowed: 3 or 6"),
    ({"name": "rod2", "levels": {"coarse": {}}}, "levels"),
])
def test_a_clashing_registration_is_refused(change, why):
    with pytest.raises(ValueError, match=why):
        register_family(dataclasses.replace(FAMILIES["beam"], **change))
    assert family_names() == ("beam", "shell", "solid")
