"""The ParaView series: a .pvd read with the standard library's XML parser, each VTU with meshio."""

import xml.etree.ElementTree as ET

import meshio
import numpy as np

from modal_data.formats import export


def test_pvd_series_one_vtu_per_mode(tmp_path, fe_set):
    paths = export(fe_set, "vtu", tmp_path)
    pvd = ET.parse(paths[0]).getroot()
    assert pvd.get("type") == "Collection"
    entries = pvd.find("Collection").findall("DataSet")
    assert [int(e.get("timestep")) for e in entries] == list(range(1, fe_set.n_modes + 1))
    for k, e in enumerate(entries):
        m = meshio.read(tmp_path / e.get("file"))
        np.testing.assert_array_equal(m.point_data["mode_shape"], fe_set.shapes.phi_E[k, :, :3])
        np.testing.assert_array_equal(m.point_data["mode_shape_rot"], fe_set.shapes.phi_E[k, :, 3:])
        np.testing.assert_array_equal(m.point_data["node_id"], np.arange(1, len(fe_set.shapes.points) + 1))
        assert m.field_data["frequency_hz"].tolist() == [fe_set.frequencies_hz[k]]
        assert int(m.field_data["mode"][0]) == k + 1
        assert bytes(m.field_data["mode_type"]).rstrip(b"\0").decode() == fe_set.mode_types[k]
