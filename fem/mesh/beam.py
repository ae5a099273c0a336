"""Beam mesh of the hollow cylinder: 2-node line elements along the axis.

Nodes at x = y = 0, z = 0 … L (body frame, m), node i at z = i·L/n, element e = (e, e + 1);
cell type meshio ``"line"``. The section (A, I, J) lives in the body, not in the mesh.
Optional ``z_breaks`` (m) put nodes at given positions, each replacing the nearest uniform one
(:func:`fem.mesh.base.edge_positions`); ``theta_breaks_deg`` is accepted for a common call
signature and has no effect (the beam has no angular coordinate).
"""

import numpy as np

from fem.body import HollowCylinder
from fem.errors import require_count
from fem.mesh.base import Mesh, break_counts, edge_positions

# Measured on the base-clamped transmitter, first six distinct frequencies (bending 1 12.166 Hz,
# torsion 1 25.38, bending 2 39.33, axial 1 40.93, torsion 2 76.15, bending 3 77.60): the
# largest change is 0.87 % from 10 → 20, 0.22 % from 20 → 40 and 0.056 % from 40 → 80 elements
# (O(h²), bending 3 worst), so the two finest levels agree well within 0.3 %.
LEVELS = {
    "coarse": {"n_elements": 10},
    "default": {"n_elements": 40},
    "fine": {"n_elements": 80},
}


def node_count(n_elements: int) -> int:
    """Nodes of :func:`make_mesh` for these counts, without building it (before any breaks)."""
    return n_elements + 1


def make_mesh(body: HollowCylinder, n_elements: int, z_breaks=(), theta_breaks_deg=()) -> Mesh:
    """``n_elements`` equal 2-node line elements from z = 0 to z = body.length on the axis (m),
    with nodes also at ``z_breaks`` (m)."""
    n = require_count("n_elements", n_elements, 1)
    z = edge_positions(body.length, n, z_breaks) if len(z_breaks) else np.linspace(0.0, body.length, n + 1)
    points = np.zeros((z.size, 3))
    points[:, 2] = z
    cells = np.column_stack([np.arange(z.size - 1), np.arange(1, z.size)])
    return Mesh(points, cells, "line", {"n_elements": n, **break_counts(z_breaks)})
