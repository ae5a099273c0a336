"""Solid mesh of the hollow cylinder through the wall: 20-node hexahedra ("hexahedron20").

``n_theta`` elements around, ``n_r`` through the wall (ri..ro), ``n_z`` along the axis (z = 0..L),
body frame of :mod:`fem.body`, metres. Every node lies on its true radius: mid-edge nodes of
circumferential edges sit on the arc at the mid angle, so the isoparametric map bends the
elements onto the cylinder. The mesh is closed in θ (no duplicated seam nodes).

Node order per cell is meshio "hexahedron20" (:data:`fem.mesh.node_order.HEX20_NATURAL_COORDS`),
with the natural axes ξ → r, η → θ, ζ → z, which makes the Jacobian positive
(e_r × e_θ = e_z).

Nodes are the points of a structured quadratic (θ, r, z) grid with 2·n_theta × (2·n_r + 1) ×
(2·n_z + 1) points, minus the face and body centres a serendipity element does not use (grid
points with two or three odd indices), numbered θ-major, then r, then z.

Optional ``z_breaks`` (m) and ``theta_breaks_deg`` (deg from t1 towards t2) put element edges
(rings, meridians) at given positions, each replacing the nearest uniform edge
(:func:`fem.mesh.base.edge_positions`); an attachment patch's edges then lie on the mesh.

:func:`interpolation` carries a nodal field from one such mesh to points (e.g. another level's
nodes), for a start block of an eigen solve on the other mesh.
"""

import numpy as np
import scipy.sparse as sp

from fem.element.hex20 import shape_functions
from fem.errors import require_count
from fem.mesh.base import Mesh, break_counts, edge_positions, quadratic_positions
from fem.mesh.node_order import HEX20_NATURAL_COORDS

# Named levels from the refinement study (docs/MEASUREMENTS.md, bench/refinement_study.py):
# default → fine moves the first six distinct frequencies < 0.19 %; coarse is for quick runs only.
LEVELS = {
    "coarse": {"n_theta": 16, "n_r": 1, "n_z": 6},
    "default": {"n_theta": 32, "n_r": 2, "n_z": 12},
    "fine": {"n_theta": 48, "n_r": 3, "n_z": 16},
}


def node_count(n_theta: int, n_r: int, n_z: int) -> int:
    """Nodes of :func:`make_mesh` for these counts, without building it (before any breaks): per θ division the
    corners and θ-edge mid-nodes ((n_r+1)(n_z+1) each), r-edge and z-edge mid-nodes."""
    return n_theta * (2 * (n_r + 1) * (n_z + 1) + n_r * (n_z + 1) + (n_r + 1) * n_z)


def make_mesh(body, n_theta: int, n_r: int, n_z: int, z_breaks=(), theta_breaks_deg=()) -> Mesh:
    """Hex20 mesh of ``body`` (a :class:`fem.body.HollowCylinder`) with the given element counts
    (before breaks), element edges also at ``z_breaks`` (m) and ``theta_breaks_deg`` (deg)."""
    n_theta = require_count("n_theta", n_theta, 3)
    n_r = require_count("n_r", n_r, 1)
    n_z = require_count("n_z", n_z, 1)
    counts = {"n_theta": n_theta, "n_r": n_r, "n_z": n_z, **break_counts(z_breaks, theta_breaks_deg)}
    # grid positions of the quadratic nodes (index 2k an edge); the uniform case as always computed
    theta_q = (quadratic_positions(edge_positions(2.0 * np.pi, n_theta, np.radians(theta_breaks_deg), periodic=True))
               if len(theta_breaks_deg) else np.pi * np.arange(2 * n_theta + 1) / n_theta)
    z_q = (quadratic_positions(edge_positions(body.length, n_z, z_breaks)) if len(z_breaks)
           else body.length * np.arange(2 * n_z + 1) / (2 * n_z))
    n_theta, n_z = (theta_q.size - 1) // 2, (z_q.size - 1) // 2
    gt, gr, gz = 2 * n_theta, 2 * n_r + 1, 2 * n_z + 1
    it, ir, iz = np.meshgrid(np.arange(gt), np.arange(gr), np.arange(gz), indexing="ij")
    keep = (it % 2 + ir % 2 + iz % 2) <= 1  # corners and mid-edge points only
    number = np.full(keep.shape, -1, dtype=np.int64)
    number[keep] = np.arange(np.count_nonzero(keep))

    theta = theta_q[it[keep]]
    radius = body.ri + (body.ro - body.ri) * ir[keep] / (2 * n_r)
    z = z_q[iz[keep]]
    points = np.column_stack([radius * np.cos(theta), radius * np.sin(theta), z])

    et, er, ez = np.meshgrid(np.arange(n_theta), np.arange(n_r), np.arange(n_z), indexing="ij")
    off = (HEX20_NATURAL_COORDS + 1).astype(np.int64)  # grid offsets of the 20 nodes: (ξ→r, η→θ, ζ→z)
    cells = number[(2 * et.reshape(-1, 1) + off[:, 1]) % gt,
                   2 * er.reshape(-1, 1) + off[:, 0],
                   2 * ez.reshape(-1, 1) + off[:, 2]]
    return Mesh(points, cells, "hexahedron20", counts)


def _cylindrical(points: np.ndarray) -> np.ndarray:
    """(θ in [0, 2π), r, z) of body-frame points (m)."""
    theta = np.mod(np.arctan2(points[:, 1], points[:, 0]), 2.0 * np.pi)
    theta[theta > 2.0 * np.pi * (1.0 - 1e-12)] = 0.0  # a seam point's round-off below 2π
    return np.column_stack([theta, np.hypot(points[:, 0], points[:, 1]), points[:, 2]])


def interpolation(source: Mesh, points: np.ndarray) -> sp.csr_matrix:
    """W (n_points × source.n_nodes): a nodal field u of the :func:`make_mesh` mesh ``source``
    (breaks allowed) at body-frame ``points`` (m) is W u, by the hex20 shape functions of the
    element holding each point, at natural coordinates linear in (r, θ, z) across the element
    (the isoparametric map bends its edges onto the arcs, so off the nodes this is an
    approximation of the element's own interpolation, of the order of its curvature). Points
    beyond the tube's radii or ends are taken at the nearest element's face."""
    grid = [np.unique(np.round(c, 12)) for c in _cylindrical(source.points).T]  # quadratic positions of θ, r, z
    theta_edges = np.r_[grid[0][0::2], grid[0][0] + 2.0 * np.pi]  # closed in θ: the seam's edge once more
    edges = (theta_edges, grid[1][0::2], grid[2][0::2])
    p = _cylindrical(np.asarray(points, dtype=float))
    index, natural = [], []
    for c, e in zip(p.T, edges):
        k = np.clip(np.searchsorted(e, c, side="right") - 1, 0, e.size - 2)
        index.append(k)
        natural.append(np.clip(2.0 * (c - e[k]) / (e[k + 1] - e[k]) - 1.0, -1.0, 1.0))
    n_r, n_z = edges[1].size - 1, edges[2].size - 1
    cell = (index[0] * n_r + index[1]) * n_z + index[2]  # make_mesh's element numbering (θ, r, z)
    weights = shape_functions(np.column_stack([natural[1], natural[0], natural[2]]))[0]  # ξ → r, η → θ, ζ → z
    rows = np.repeat(np.arange(p.shape[0]), weights.shape[1])
    return sp.csr_matrix((weights.ravel(), (rows, source.cells[cell].ravel())), shape=(p.shape[0], source.n_nodes))
