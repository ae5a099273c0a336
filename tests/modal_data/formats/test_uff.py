"""UFF 164/2411/2412/55 read back by pyuff: units, 1-based nodes, elements, and the mode shapes
(MAC ≥ 0.9999 on the diagonal; values to UFF's 6 printed digits)."""

import numpy as np
import pytest

from modal_data import mac
from modal_data.formats import export
from tests.fixtures.modal_sets import hex20_set

pyuff = pytest.importorskip("pyuff")
UFF_RTOL = 5e-6  # E13.5: 6 significant digits


@pytest.mark.parametrize("kind", ["beam", "solid"])
def test_uff_read_back_by_pyuff(tmp_path, fe_set, kind):
    ms = fe_set if kind == "beam" else hex20_set(fe_set, seed=11)
    s = ms.shapes
    (path,) = export(ms, "uff", tmp_path, damping_ratio=0.01)
    sets = pyuff.UFF(str(path)).read_sets()
    assert [d["type"] for d in sets] == [164, 2411, 2412] + [55] * ms.n_modes
    units, nodes, elements, modes = sets[0], sets[1], sets[2], sets[3:]
    assert units["units_code"] == 1 and units["length"] == units["force"] == 1.0
    np.testing.assert_array_equal(nodes["node_nums"], np.arange(1, len(s.points) + 1))
    np.testing.assert_array_equal(np.column_stack([nodes["x"], nodes["y"], nodes["z"]]), s.points)
    (descriptor,) = [k for k in elements if isinstance(k, int)]
    cells = np.array([e["nodes_nums"] for e in elements[descriptor]])
    n_corner = {"beam": 2, "solid": 8}[kind]
    np.testing.assert_array_equal(cells, s.cells[:, :n_corner] + 1)
    n_comp = s.phi_E.shape[2]
    back = np.array([np.column_stack([d[f"r{c + 1}"] for c in range(n_comp)]) for d in modes])
    for k, d in enumerate(modes):
        assert d["analysis_type"] == 2 and d["mode_n"] == k + 1 and d["modal_m"] == 1.0
        assert d["modal_damp_vis"] == pytest.approx(0.01)
        np.testing.assert_array_equal(d["node_nums"], np.arange(1, len(s.points) + 1))
        assert d["freq"] == pytest.approx(ms.frequencies_hz[k], rel=UFF_RTOL)
    np.testing.assert_allclose(back, s.phi_E, rtol=UFF_RTOL, atol=UFF_RTOL * np.abs(s.phi_E).max())
    assert np.diag(mac(back, s.phi_E)).min() >= 0.9999
