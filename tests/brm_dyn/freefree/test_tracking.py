"""brm_dyn.freefree.tracking: ids follow the shapes through a crossing, not the sort order."""

import numpy as np
import pytest

from brm_dyn.errors import FreeFreeInputError
from brm_dyn.freefree.tracking import labels_by_id, mode_labels, track_modes


def _crossing(n_alpha=21):
    """Three modes over α: 'a' rises from 10 to 20 Hz, 'b' stays at 15 Hz, 'c' at 30 Hz; each
    shape turns slowly with α. Returns sorted frequencies, sorted shapes and the true names."""
    alpha = np.linspace(0.0, np.pi, n_alpha)
    rng = np.random.default_rng(0)
    base = np.linalg.qr(rng.normal(size=(8, 3)))[0]
    freqs, shapes, names = [], [], []
    for a in alpha:
        f = np.array([10.0 + 10.0 * a / np.pi, 15.0, 30.0])
        turn = np.eye(8) + 0.05 * a * (np.outer(base[:, 0], base[:, 1]) - np.outer(base[:, 1], base[:, 0]))
        s = turn @ base
        order = np.argsort(f)
        freqs.append(f[order]), shapes.append(s[:, order]), names.append(np.array(["a", "b", "c"])[order])
    return np.array(freqs), np.array(shapes), np.array(names)


def test_ids_follow_the_modes_through_a_crossing():
    freqs, shapes, names = _crossing()
    ids = track_modes(shapes)
    assert not np.all(names == names[0])  # the sort order does swap
    for i in range(len(ids)):
        for k in range(3):
            # one id per physical mode at every angle
            assert names[i][k] == names[0][list(ids[0]).index(ids[i, k])]
    # the rising mode's frequency, read by id, is monotone: the curve crosses instead of bouncing
    rising = ids[0][list(names[0]).index("a")]
    f_by_id = np.array([freqs[i][list(ids[i]).index(rising)] for i in range(len(ids))])
    assert np.all(np.diff(f_by_id) > 0) and f_by_id[-1] == pytest.approx(20.0)


def test_labels_by_dominant_body_and_type():
    q = np.array([[0.9, 0.1], [0.1, 0.2], [0.0, 0.95]])  # τ: 2 modes, ρ: 1 mode
    labels = mode_labels(q, 2, {"transmitter": ("bending_t1", "torsion"), "receiver": ("shell",)})
    assert labels == ["transmitter bending_t1", "receiver shell"]
    assert labels_by_id(np.array([[0, 1], [1, 0], [0, 1]]), [["x", "y"], ["y", "x"], ["x", "z"]]) == {0: "x", 1: "y"}
    with pytest.raises(FreeFreeInputError, match="q"):
        mode_labels(q, 1, {"transmitter": ("a",), "receiver": ("b",)})
    with pytest.raises(FreeFreeInputError, match="shapes"):
        track_modes(np.zeros((3, 4)))
