"""Mesh refinement study of the base-clamped transmitter for every element family.

For each family it solves the named levels (coarse, default, fine) plus one level finer than
``fine``, and prints the first six *distinct* cantilever frequencies (degenerate pairs counted
once) and the largest relative change between consecutive levels. The design rule
(issue 2): the two finest levels differ by < 0.3 %, and ``fine`` sits at that converged level.
Prints a table; asserts nothing.

Usage: python bench/refinement_study.py [beam,shell,solid]
"""

import sys
import time

import numpy as np

from fem.body import transmitter
from fem.model import build_model, mesh_counts
from fem.modes import cantilever_modes
from modal_data import distinct_frequencies

BEYOND_FINE = {"beam": {"n_elements": 160}, "shell": {"n_theta": 48, "n_z": 24},
               "solid": {"n_theta": 64, "n_r": 4, "n_z": 24}}


def study(family: str) -> None:
    body = transmitter()
    ladder = [(lvl, mesh_counts(family, lvl)) for lvl in ("coarse", "default", "fine")]
    ladder.append(("beyond", BEYOND_FINE[family]))
    prev = None
    print(f"\n{family}: first six distinct cantilever frequencies (Hz), max change vs previous level")
    for name, counts in ladder:
        t0 = time.perf_counter()
        model = build_model(body, family, **counts)
        res = cantilever_modes(model, n_modes=12)
        f = distinct_frequencies(res.frequencies_hz, 6)
        change = "" if prev is None else f"  max change {100 * np.max(np.abs(f / prev - 1)):.3f} %"
        print(f"  {name:8s} {counts!s:42s} dof={model.n_dof:7d} {time.perf_counter() - t0:6.1f} s  "
              + " ".join(f"{x:9.4f}" for x in f) + change, flush=True)
        prev = f


if __name__ == "__main__":
    for fam in (sys.argv[1].split(",") if len(sys.argv) > 1 else ("beam", "shell", "solid")):
        study(fam)
