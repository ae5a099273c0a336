"""Attachment of the body at point A (thesis Eq 11): a 6-DOF reference node joined rigidly
(RBE2-like) to an attachment region, by exact constraint elimination (no penalty).

Every DOF of every region node is slaved to A: u = u_A + θ_A × (x − A) for translations and
θ = θ_A for rotations (6-DOF nodes). The retained DOF are the interior DOF ``I`` (all DOF of
non-region nodes, node-major order) and the six DOF of A in the order (tx, ty, tz, rx, ry, rz),
body frame, about A. Clamping A (the cantilever condition) therefore fixes every region node.

Regions:

- :class:`BaseRegion` — the z = 0 end face (the default; the beam's base node).
- :class:`SidePatch` — a clamped patch on the outer wall: axial centre and length (m), angular
  width and azimuth (deg, azimuth measured from t1 towards t2). On the shell the "outer wall" is
  the outermost node layer (the mid-surface); on the beam, which has no wall, the patch is
  the beam nodes inside its axial extent (a rigid link from the wall to the axis).
"""

from dataclasses import asdict, dataclass

import numpy as np
import scipy.sparse as sp

from fem.errors import FEInputError, require
from fem.mesh import Mesh
from fem.model import FEModel, rigid_body_field


@dataclass(frozen=True)
class BaseRegion:
    """All nodes on the base face z = 0 (within ``tol`` m)."""

    tol: float = 1e-9

    def select(self, mesh: Mesh) -> np.ndarray:
        return np.flatnonzero(mesh.points[:, 2] <= self.tol)

    def describe(self) -> dict:
        return {"kind": "base", **asdict(self)}


@dataclass(frozen=True)
class SidePatch:
    """Nodes on the outer wall with |z − z_centre| ≤ z_length/2 and angular distance to
    ``azimuth_deg`` ≤ angular_width_deg/2 (m, deg; tolerance ``tol`` m on the bounds)."""

    z_centre: float
    z_length: float
    angular_width_deg: float
    azimuth_deg: float = 0.0
    tol: float = 1e-9

    def __post_init__(self):
        for name in ("z_centre", "z_length", "angular_width_deg", "azimuth_deg"):
            v = getattr(self, name)
            require(isinstance(v, (int, float)) and np.isfinite(v), name, v, "a finite number")
        require(self.z_length > 0.0, "z_length", self.z_length, "z_length > 0 m")
        require(0.0 < self.angular_width_deg <= 360.0, "angular_width_deg", self.angular_width_deg,
                "0 < angular_width_deg <= 360")

    def select(self, mesh: Mesh) -> np.ndarray:
        p = mesh.points
        in_z = np.abs(p[:, 2] - self.z_centre) <= 0.5 * self.z_length + self.tol
        r = np.hypot(p[:, 0], p[:, 1])
        if r.max() <= self.tol:  # beam: nodes on the axis
            return np.flatnonzero(in_z)
        on_wall = r >= r.max() - 1e-6 * r.max()
        theta = np.degrees(np.arctan2(p[:, 1], p[:, 0]))
        dist = np.abs((theta - self.azimuth_deg + 180.0) % 360.0 - 180.0)
        in_arc = dist <= 0.5 * self.angular_width_deg + np.degrees(self.tol / max(r.max(), self.tol))
        return np.flatnonzero(in_z & on_wall & in_arc)

    def describe(self) -> dict:
        return {"kind": "side", **asdict(self)}


@dataclass(frozen=True)
class Partition:
    """Eq 11 partitions after eliminating the region DOF in favour of A.

    ``interior``: global DOF indices of I; ``region_nodes``: the slaved nodes;
    ``G_region``: (n_region_dof × 6) slaving map; blocks K_II, K_IA, K_AA, M_II, M_IA, M_AA."""

    interior: np.ndarray
    region_nodes: np.ndarray
    region_dofs: np.ndarray
    G_region: np.ndarray
    K_II: sp.csr_matrix
    K_IA: np.ndarray
    K_AA: np.ndarray
    M_II: sp.csr_matrix
    M_IA: np.ndarray
    M_AA: np.ndarray


def region_from_config(kind: str, **params):
    """``"base"`` → :class:`BaseRegion`; ``"side"`` → :class:`SidePatch` (params as its fields)."""
    require(kind in ("base", "side"), "attachment", kind, "'base' or 'side'")
    return BaseRegion(**params) if kind == "base" else SidePatch(**params)


def partition(model: FEModel, region, point=(0.0, 0.0, 0.0)) -> Partition:
    """Eliminate the region DOF exactly (RBE2 slaving to A at ``point``, body frame, m) and
    return the Eq 11 blocks. Raises FEInputError if the region catches no node."""
    nodes = region.select(model.mesh)
    if nodes.size == 0:
        raise FEInputError(f"attachment region {region.describe()} catches no node of the "
                           f"{model.family} mesh; allowed: a region containing at least one node")
    dpn = model.dofs_per_node
    region_dofs = (nodes[:, None] * dpn + np.arange(dpn)).ravel()
    mask = np.ones(model.n_dof, dtype=bool)
    mask[region_dofs] = False
    interior = np.flatnonzero(mask)
    g = rigid_body_field(model.mesh.points[nodes], dpn, point)

    def blocks(a):
        a_i = a.tocsr()[interior]  # the interior rows once, for both column selections
        a_rr = a[region_dofs][:, region_dofs]
        return a_i[:, interior].tocsr(), np.asarray(a_i[:, region_dofs] @ g), g.T @ (a_rr @ g)

    k_ii, k_ia, k_aa = blocks(model.K)
    m_ii, m_ia, m_aa = blocks(model.M)
    return Partition(interior, nodes, region_dofs, g, k_ii, k_ia, k_aa, m_ii, m_ia, m_aa)
