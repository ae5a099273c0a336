"""The mesh container shared by every element family."""

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Mesh:
    """Node coordinates ``points`` (n_nodes × 3, body frame, m) and ``cells``
    (n_elements × nodes_per_element, meshio node order for ``cell_type``)."""

    points: np.ndarray
    cells: np.ndarray
    cell_type: str  # meshio name: "line", "quad8", "quad9", "hexahedron20", "hexahedron27"
    counts: dict = field(default_factory=dict)  # the division counts it was built from

    @property
    def n_nodes(self) -> int:
        return self.points.shape[0]

    @property
    def n_elements(self) -> int:
        return self.cells.shape[0]


def edge_positions(span: float, n: int, breaks=(), periodic: bool = False) -> np.ndarray:
    """Element edge positions on [0, span]: ``n`` equal intervals, with each position of
    ``breaks`` made an edge by replacing the uniform edges closer than half an interval to it
    (so a break moves its nearest edge; the ends 0 and span stay unless ``periodic``). Returns
    the sorted edges; for ``periodic`` (an angle, span = 360°) the last edge is the first + span.

    Used to put mesh rings and meridians on an attachment patch's edges, so that a patch given
    in metres and degrees selects the same physical region on every mesh level."""
    h = span / n
    uniform = np.linspace(0.0, span, n + 1)
    b = np.asarray(breaks, dtype=float).ravel()
    if periodic:
        b = np.unique(np.mod(b, span))
        uniform = uniform[:-1]
        gap = np.abs((uniform[:, None] - b[None, :] + 0.5 * span) % span - 0.5 * span)
    else:
        b = np.unique(b[(b > 0.0) & (b < span)])
        gap = np.abs(uniform[:, None] - b[None, :])
        gap[[0, -1]] = np.inf
    keep = np.all(gap >= 0.5 * h - 1e-12 * span, axis=1) if b.size else np.ones(uniform.size, bool)
    edges = np.unique(np.r_[uniform[keep], b])
    return np.r_[edges, edges[0] + span] if periodic else edges


def break_counts(z_breaks=(), theta_breaks_deg=()) -> dict:
    """The break positions as :attr:`Mesh.counts` entries (only those given), so that a mesh
    records what it was built from."""
    out = {"z_breaks": [float(v) for v in np.ravel(z_breaks)],
           "theta_breaks_deg": [float(v) for v in np.ravel(theta_breaks_deg)]}
    return {k: v for k, v in out.items() if v}


def quadratic_positions(edges: np.ndarray) -> np.ndarray:
    """Edges interleaved with the interval midpoints: the node positions of quadratic elements
    (index 2k an edge, 2k + 1 the midpoint of interval k)."""
    out = np.empty(2 * edges.size - 1)
    out[0::2] = edges
    out[1::2] = 0.5 * (edges[:-1] + edges[1:])
    return out
