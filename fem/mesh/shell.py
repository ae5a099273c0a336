"""Mid-surface mesh of the hollow cylinder for the Reissner–Mindlin shell (9-node quadrilaterals).

The surface is the cylinder of radius (ri + ro)/2 (body frame, m; z from 0 to L along the axis),
cut into ``n_theta`` elements around and ``n_z`` along. Cells are meshio ``quad9`` (VTK
biquadratic quad): corners 0–3 counter-clockwise seen from outside, mid-sides 4 (0–1), 5 (1–2),
6 (2–3), 7 (3–0), centre 8. Local ξ runs with θ (from t1 towards t2), η with z, so
x,ξ × x,η points radially outward. Every node lies exactly on the cylinder: mid-side and centre
nodes sit at the half angles on the arc, not on chords. The mesh is closed around θ (the seam
nodes are shared, none duplicated).

Node numbering: ring-major, ``node = j · (2 n_theta) + i`` with i the angular index
(θ_i = π i / n_theta) and j the axial index (z_j = L j / (2 n_z)).

Optional ``z_breaks`` (m) and ``theta_breaks_deg`` (deg) put element edges at given positions,
each replacing the nearest uniform edge (:func:`fem.mesh.base.edge_positions`; the spacing is
then no longer uniform), so that an attachment patch's edges lie on the mesh.
"""

import numpy as np

from fem.body import HollowCylinder
from fem.errors import require_count
from fem.mesh.base import Mesh, break_counts, edge_positions, quadratic_positions
from fem.mesh.node_order import QUAD9_NATURAL_COORDS

# Named levels from the refinement study (docs/MEASUREMENTS.md, bench/shell_study.py):
# default 16x8 → fine 32x16 moves the first six distinct frequencies < 0.13 %; coarse 8x4 is
# 1.3 % stiff on ovalling.
LEVELS = {
    "coarse": {"n_theta": 8, "n_z": 4},
    "default": {"n_theta": 16, "n_z": 8},
    "fine": {"n_theta": 32, "n_z": 16},
}

# The 3 × 3 node pattern of element (p, q) as (di, dj) offsets, in meshio quad9 order.
_QUAD9_OFFSETS = (QUAD9_NATURAL_COORDS + 1).astype(np.int64)
MIN_N_THETA = 3  # three quadratic arcs (six nodes around) are the fewest that close the tube


def node_count(n_theta: int, n_z: int) -> int:
    """Nodes of :func:`make_mesh` for these counts, without building it (before any breaks) (closed in θ)."""
    return 2 * n_theta * (2 * n_z + 1)


def make_mesh(body: HollowCylinder, n_theta: int, n_z: int, z_breaks=(), theta_breaks_deg=()) -> Mesh:
    """quad9 mesh of the mid-surface: ``n_theta`` (≥ 3) elements around, ``n_z`` (≥ 1) along
    (before breaks), element edges also at ``z_breaks`` (m) and ``theta_breaks_deg`` (deg)."""
    require_count("n_theta", n_theta, MIN_N_THETA)
    require_count("n_z", n_z, 1)
    counts = {"n_theta": int(n_theta), "n_z": int(n_z), **break_counts(z_breaks, theta_breaks_deg)}
    theta = (quadratic_positions(edge_positions(2.0 * np.pi, n_theta, np.radians(theta_breaks_deg), periodic=True))[:-1]
             if len(theta_breaks_deg) else np.pi * np.arange(2 * n_theta) / n_theta)
    z = (quadratic_positions(edge_positions(body.length, n_z, z_breaks)) if len(z_breaks)
         else np.linspace(0.0, body.length, 2 * n_z + 1))
    n_theta, n_z = theta.size // 2, (z.size - 1) // 2
    n_i, n_j = 2 * n_theta, 2 * n_z + 1
    r = body.mid_radius
    tt, zz = np.meshgrid(theta, z)  # (n_j, n_i): ring-major
    points = np.column_stack([r * np.cos(tt).ravel(), r * np.sin(tt).ravel(), zz.ravel()])
    p, q = np.meshgrid(np.arange(n_theta), np.arange(n_z), indexing="ij")
    i = (2 * p.ravel()[:, None] + _QUAD9_OFFSETS[:, 0]) % n_i  # periodic in θ
    j = 2 * q.ravel()[:, None] + _QUAD9_OFFSETS[:, 1]
    cells = j * n_i + i
    return Mesh(points, cells, "quad9", counts)
