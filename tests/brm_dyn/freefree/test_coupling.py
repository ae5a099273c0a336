"""FE coupling vs Figure 14 and the physical bound Σ M_AEOᵀ M_AEO ≤ M_ARO."""

import numpy as np

from brm_dyn.freefree.coupling import bound_ratio, compare_coupling, thesis_bounds
from brm_dyn.freefree.fe_case import fe_system


def test_thesis_violates_the_bound_by_four_orders():
    b = thesis_bounds()
    assert b["transmitter"] > 1e4 and b["receiver"] > 2e4 and 1e4 < b["spacecraft"] < 3e4


def test_fe_like_coupling_respects_the_bound(truss_sets, truss_layout):
    cmp = compare_coupling(truss_sets, truss_layout)
    assert all(v <= 1.0 for v in cmp.fe_bound.values())
    # with every mode the sum reaches M_ARO minus the plate's own inertia: close to, below 1
    system, *_ = fe_system(truss_sets, truss_layout, [0.0])
    for body in truss_sets:
        s = getattr(system, body)
        r = bound_ratio(s.M_AEO[0, :, 3:], s.M_ARO[0, 3:, 3:])
        assert cmp.fe_bound[body] <= r < 1.0
    np.testing.assert_allclose(cmp.fe_M_AEO["receiver"], system.receiver.M_AEO[0, :5, 3:])
    assert cmp.row_norm_ratio["transmitter"].shape == (5,)
    assert "Figure 14" in cmp.report()
