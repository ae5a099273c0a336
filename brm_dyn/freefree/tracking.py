"""Free-free modes followed over the gimbal angle α by their shapes, not by sort order.

Sorting the roots at each α pairs different physical modes where two curves cross (a coupled
root passing an uncoupled ovalling root) and swaps colours in a plot. Here a mode keeps its
id from one angle to the next by the assignment that maximizes the summed MAC
(:func:`modal_data.mac.mac`) between the neighbouring angles' shapes (Hungarian algorithm,
``scipy.optimize.linear_sum_assignment``), so crossings stay crossings and veerings show as
the exchange of shapes they are. Ids are 0 … n − 1, the sort order at the first angle.

Labels: for Eq 24 modes x = (q_τ, q_ρ, U) with unit modal masses, the elastic kinetic energy
of body b is Σ q_b²; the dominant body is the larger one and the type that of its cantilever
mode with the largest |q| (bending_t1, bending_t2, torsion, axial, shell).
"""

from collections import Counter

import numpy as np
from scipy.optimize import linear_sum_assignment

from brm_dyn.errors import FreeFreeInputError, check
from modal_data.mac import degenerate_groups, mac


def track_modes(shapes, frequencies=None) -> np.ndarray:
    """Mode ids (n_α, n) for ``shapes`` (n_α, n_values, n): column j of shapes[i] is the j-th
    root (sort order) at angle i. ids[i, j] is the tracked id of root j at angle i.

    ``frequencies`` (n_α, n), optional: within a degenerate group at one angle (any rotation
    of its shapes is as valid) the ids are kept in ascending order, so that a pair does not
    swap colours from angle to angle at random."""
    shapes = np.asarray(shapes)
    check(shapes.ndim == 3 and shapes.shape[2] >= 1, FreeFreeInputError, "shapes (shape)", shapes.shape,
          "(n_α, n_values, n_modes)")
    n_alpha, _, n = shapes.shape
    ids = np.empty((n_alpha, n), dtype=int)
    ids[0] = np.arange(n)
    for i in range(1, n_alpha):
        previous, current = linear_sum_assignment(-mac(shapes[i - 1].T, shapes[i].T))
        ids[i, current] = ids[i - 1, previous]
        if frequencies is not None:
            for group in degenerate_groups(np.asarray(frequencies)[i]):
                ids[i, group] = np.sort(ids[i, group])
    return ids


def mode_labels(q, n_tau: int, types: dict) -> list:
    """Per mode (columns of the elastic part ``q`` (n_τ + n_ρ, n) of Eq 24 modes): "<body>
    <type>" of the dominant body and its dominant cantilever mode (module docstring).
    ``types``: {"transmitter": n_τ types, "receiver": n_ρ types}."""
    q = np.asarray(q)
    check(q.shape[0] == n_tau + len(types["receiver"]) and len(types["transmitter"]) == n_tau,
          FreeFreeInputError, "q (rows)", q.shape[0], f"{n_tau} + {len(types['receiver'])} modal coordinates")
    out = []
    for col in q.T:
        blocks = {"transmitter": col[:n_tau], "receiver": col[n_tau:]}
        body = max(blocks, key=lambda b: float(np.sum(blocks[b] ** 2)))
        out.append(f"{body} {types[body][int(np.argmax(np.abs(blocks[body])))]}")
    return out


def labels_by_id(ids: np.ndarray, labels_per_angle: list) -> dict:
    """{id: the label it has at most angles} from ``ids`` (n_α, n) and per-angle label lists
    (sort order)."""
    votes = {}
    for row, labels in zip(ids, labels_per_angle):
        for k, label in zip(row, labels):
            votes.setdefault(int(k), Counter())[label] += 1
    return {k: c.most_common(1)[0][0] for k, c in sorted(votes.items())}
