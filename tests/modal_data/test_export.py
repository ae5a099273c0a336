"""VTU (meshio, one vector field per mode) and CSV (pandas, one row per mode) exports."""

import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pandas as pd
import pytest

from modal_data import ModalDataError, read_modal_set, write_modal_set
from modal_data.export import mode_field_name, vtu_mesh
from tests.fixtures.modal_sets import hex20_set


def test_field_name_format():
    assert mode_field_name(0) == "mode_01" and mode_field_name(9) == "mode_10"


def test_vtu_field_data_and_node_ids_read_by_an_xml_parser(written_fe_set, fe_set):
    """The FieldData block as VTK lays it out, read with the standard library's XML parser."""
    root = ET.parse(written_fe_set.with_suffix(".vtu")).getroot()
    grid = root.find("UnstructuredGrid")
    assert [c.tag for c in grid][:2] == ["FieldData", "Piece"]
    arrays = {a.get("Name"): a for a in grid.find("FieldData")}
    assert [float(v) for v in arrays["frequencies_hz"].text.split()] == fe_set.frequencies_hz.tolist()
    np.testing.assert_array_equal([float(v) for v in arrays["omega_rad_s"].text.split()], fe_set.omega_rad_s)
    codes = bytes(int(v) for v in arrays["mode_types"].text.split())
    assert codes.split(b"\0")[:-1] == [t.encode() for t in fe_set.mode_types]
    m = meshio.read(written_fe_set.with_suffix(".vtu"))
    assert bytes(m.field_data["mode_types"]).split(b"\0")[:-1] == [t.encode() for t in fe_set.mode_types]
    np.testing.assert_array_equal(m.field_data["frequencies_hz"], fe_set.frequencies_hz)
    np.testing.assert_array_equal(m.point_data["node_id"], np.arange(1, len(fe_set.shapes.points) + 1))


def test_vtu_of_written_set_has_every_mode(written_fe_set, fe_set):
    m = meshio.read(written_fe_set.with_suffix(".vtu"))
    s = fe_set.shapes
    assert np.array_equal(m.points, s.points)
    assert [c.type for c in m.cells] == ["line"] and np.array_equal(m.cells[0].data, s.cells)
    for k in range(fe_set.n_modes):
        name = mode_field_name(k)
        assert np.array_equal(m.point_data[name], s.phi_E[k, :, :3])  # Warp By Vector input
        assert np.array_equal(m.point_data[f"{name}_rot"], s.phi_E[k, :, 3:])
    for j, dof in enumerate(("tx", "ty", "tz", "rx", "ry", "rz")):
        assert np.array_equal(m.point_data[f"constraint_{dof}"], s.phi_R[j, :, :3])
    assert len(m.point_data) == 2 * fe_set.n_modes + 6 + 1  # + node_id


def test_vtu_hexahedron20_three_components(tmp_path, fe_set):
    """A solid-like set: one hex20 brick, 3 components, no rotation fields."""
    ms = hex20_set(fe_set, seed=7)
    path = write_modal_set(tmp_path, ms)
    assert np.array_equal(read_modal_set(path).shapes.phi_E, ms.shapes.phi_E)
    m = meshio.read(path.with_suffix(".vtu"))
    assert m.cells[0].type == "hexahedron20" and m.cells[0].data.shape == (1, 20)
    names = sorted(m.point_data)
    assert not any(n.endswith("_rot") for n in names) and len(names) == fe_set.n_modes + 6 + 1
    assert np.array_equal(m.point_data[mode_field_name(1)], ms.shapes.phi_E[1])


def test_vtu_needs_shapes(thesis_sets):
    with pytest.raises(ModalDataError, match="shapes"):
        vtu_mesh(thesis_sets["transmitter"])


def test_csv_one_row_per_mode(written_fe_set, fe_set):
    table = pd.read_csv(written_fe_set.with_suffix(".csv"))
    dofs = ("tx", "ty", "tz", "rx", "ry", "rz")
    assert list(table.columns) == (["mode", "frequency_hz", "omega_rad_s", "type"]
                                   + [f"effective_mass_fraction_{d}" for d in dofs] + [f"cumulative_{d}" for d in dofs])
    assert len(table) == fe_set.n_modes and list(table["mode"]) == [1, 2, 3, 4]
    text = pd.read_csv(written_fe_set.with_suffix(".csv"), dtype=str)  # repr-exact, whatever the pandas
    assert np.array_equal([float(x) for x in text["frequency_hz"]], fe_set.frequencies_hz)
    assert np.array_equal([float(x) for x in text["omega_rad_s"]], fe_set.omega_rad_s)
    assert list(table["type"]) == list(fe_set.mode_types)
    per_mode = table[[f"effective_mass_fraction_{d}" for d in dofs]].to_numpy()
    cumulative = table[[f"cumulative_{d}" for d in dofs]].to_numpy()
    assert np.allclose(per_mode, fe_set.M_AE**2 / np.diag(fe_set.M_AR), rtol=1e-14)
    assert np.allclose(cumulative, np.cumsum(per_mode, axis=0), rtol=1e-14)
    assert np.all(cumulative[-1] <= 1.0)


def test_thesis_set_has_no_exports(tmp_path, thesis_sets):
    write_modal_set(tmp_path, thesis_sets["receiver"])
    assert sorted(p.suffix for p in tmp_path.iterdir()) == [".json"]
