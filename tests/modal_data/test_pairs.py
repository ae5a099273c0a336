"""Degenerate-pair grouping shared by the FE stage, the report and the benches."""

import numpy as np

from modal_data import PAIR_RTOL, degenerate_groups, distinct_frequencies


def test_groups_and_distinct():
    f = [1.0, 1.0 + 1e-7, 2.0, 2.0 + 1e-4, 3.0, 3.0, 3.0, 4.0]
    assert degenerate_groups(f) == [[0, 1], [2], [3], [4, 5, 6], [7]]  # 5e-5 apart is split
    np.testing.assert_allclose(distinct_frequencies(f, 4), [1.0, 2.0, 2.0 + 1e-4, 3.0])
    assert distinct_frequencies(f).size == 5


def test_gap_at_the_tolerance():
    assert degenerate_groups([1.0, 1.0 + 0.5 * PAIR_RTOL]) == [[0, 1]]
    assert degenerate_groups([1.0, 1.0 + 2.0 * PAIR_RTOL]) == [[0], [1]]
    assert degenerate_groups([]) == []
