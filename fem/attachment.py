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
  the beam nodes inside its axial extent (a rigid link from the wall to the axis). It selects
  nodes, so on a mesh whose rings and meridians miss its edges it shrinks to the node grid:
  :func:`patch_breaks` gives the edge positions to build the mesh with, :func:`region_extent`
  the extent actually selected.
- :class:`ElasticPatch` — the same rectangle of outer wall on translational springs to A
  (stiffness per unit area, each of tx, ty, tz), integrated exactly over the part of each wall
  face inside the rectangle: no DOF is eliminated, the stiffness is continuous in the patch's
  edges on any mesh, and only the springs change with the patch (K and M stay as assembled).
  Springs to A's rigid motion u_A + θ_A × (x − A) give K_II = K + K_s, K_IA = −K_s G,
  K_AA = Gᵀ K_s G with G the rigid-body field of all nodes (:func:`fem.model.rigid_body_field`).
"""

import dataclasses
import weakref
from dataclasses import asdict, dataclass

import numpy as np
import scipy.sparse as sp

from fem.errors import FEInputError, require
from fem.mesh import Mesh
from fem.model import FAMILIES, FEModel, element_family, rigid_body_field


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
        dist = np.abs(angle_from(p, self.azimuth_deg))
        in_arc = dist <= 0.5 * self.angular_width_deg + np.degrees(self.tol / max(r.max(), self.tol))
        return np.flatnonzero(in_z & on_wall & in_arc)

    def describe(self) -> dict:
        return {"kind": "side", **asdict(self)}



def angle_from(points: np.ndarray, azimuth_deg: float) -> np.ndarray:
    """Angle of each point about the axis, from ``azimuth_deg`` (towards t2), in [−180, 180) deg."""
    return (np.degrees(np.arctan2(points[:, 1], points[:, 0])) - azimuth_deg + 180.0) % 360.0 - 180.0


def patch_breaks(patch) -> dict:
    """The element-edge positions that resolve ``patch`` (a :class:`SidePatch` or
    :class:`ElasticPatch`): its axial edges inside the tube (m) and, below 360°, its angular
    edges (deg) — the ``z_breaks`` / ``theta_breaks_deg`` of :func:`fem.model.build_mesh`."""
    z = [patch.z_centre - 0.5 * patch.z_length, patch.z_centre + 0.5 * patch.z_length]
    half = 0.5 * patch.angular_width_deg
    theta = [patch.azimuth_deg - half, patch.azimuth_deg + half] if patch.angular_width_deg < 360.0 else []
    return {"z_breaks": z, "theta_breaks_deg": theta}


def region_extent(mesh: Mesh, nodes: np.ndarray, azimuth_deg: float = 0.0) -> dict:
    """The extent of the selected ``nodes`` of ``mesh`` (a Mesh, or anything with its ``points``,
    e.g. a modal set's shapes) as computed: count, axial span z_min..z_max (m) and angular span about
    ``azimuth_deg`` (deg, from the most negative to the most positive node angle; 0 for nodes on
    the axis)."""
    p = mesh.points[nodes]
    r = np.hypot(p[:, 0], p[:, 1])
    d = angle_from(p, azimuth_deg)
    on_axis = r.size == 0 or r.max() <= 1e-9
    return {"n_nodes": int(nodes.size),
            "z_min_m": float(p[:, 2].min()) if nodes.size else np.nan,
            "z_max_m": float(p[:, 2].max()) if nodes.size else np.nan,
            "angle_min_deg": 0.0 if on_axis else float(d.min()),
            "angle_max_deg": 0.0 if on_axis else float(d.max())}


@dataclass(frozen=True)
class ElasticPatch:
    """The outer wall inside ``patch`` (its rectangle in z and θ; nodes are not selected) on
    translational springs of ``stiffness`` N/m³ (force per unit wall area per metre of relative
    displacement, the same in tx, ty, tz) to the rigid motion of A. ``stiffness`` → ∞ clamps the
    wall nodes the rectangle touches."""

    patch: SidePatch
    stiffness: float

    def __post_init__(self):
        require(isinstance(self.patch, SidePatch), "patch", self.patch, "a SidePatch")
        require(isinstance(self.stiffness, (int, float)) and np.isfinite(self.stiffness) and self.stiffness > 0.0,
                "stiffness", self.stiffness, "a finite number > 0 N/m³")

    def describe(self) -> dict:
        return {"kind": "elastic", **asdict(self.patch), "stiffness": float(self.stiffness)}


# 3 × 3 Gauss points and weights on [0, 1]² (exact for the quadratic faces' N Nᵀ)
_GAUSS, _GAUSS_W = np.polynomial.legendre.leggauss(3)
_GU, _GV = (np.meshgrid(0.5 * (_GAUSS + 1.0), 0.5 * (_GAUSS + 1.0), indexing="ij")[i].ravel() for i in (0, 1))
_GW = np.outer(_GAUSS_W, _GAUSS_W).ravel() / 4.0


@dataclass(frozen=True)
class _WallGeometry:
    """What :func:`wall_springs` needs of a model whatever the patch: the wall faces (global
    nodes), their shape functions, the wall radius R (m), each face's start angle θ0 (deg), angular
    span dθ (deg), start z0 and length dz (m), and the shape functions at the Gauss points of a
    whole face (q × face nodes, the same for every face)."""

    faces: np.ndarray
    shapes: object
    radius: float
    theta0: np.ndarray
    dtheta: np.ndarray
    z0: np.ndarray
    dz: np.ndarray
    whole_face: np.ndarray


# _WallGeometry by id(model), with a weak reference to the model (dropped with it)
_WALLS: dict = {}


def _wall_geometry(model: FEModel) -> _WallGeometry:
    """The model's :class:`_WallGeometry`, computed once per model (the reduced model of
    :mod:`fem.reduced` integrates springs on one model hundreds of times)."""
    key = id(model)
    hit = _WALLS.get(key)
    if hit is not None and hit[0]() is model:
        return hit[1]
    wall_faces = element_family(model.family).wall_faces
    if wall_faces is None:
        walled = [f.name for f in FAMILIES.values() if f.wall_faces is not None]
        raise FEInputError(f"attachment = elastic is not allowed on the {model.family} model; allowed: "
                           f"a model with a wall ({', '.join(walled)})")
    wall = wall_faces(model.mesh, model.body)
    faces, (c00, c10, c01) = wall.nodes, wall.corners
    pts = model.mesh.points
    th = np.degrees(np.arctan2(pts[:, 1], pts[:, 0]))
    geometry = _WallGeometry(faces, wall.shapes, wall.radius, th[faces[:, c00]],
                             (th[faces[:, c10]] - th[faces[:, c00]]) % 360.0, pts[faces[:, c00], 2],
                             pts[faces[:, c01], 2] - pts[faces[:, c00], 2], wall.shapes(2.0 * _GU - 1.0, 2.0 * _GV - 1.0))
    _WALLS[key] = (weakref.ref(model, lambda _: _WALLS.pop(key, None)), geometry)
    return geometry


def wall_springs(model: FEModel, region: ElasticPatch) -> sp.csr_matrix:
    """K_s (n_dof × n_dof, N/m): ∫ k Nᵀ N dA over the outer wall inside the patch rectangle, on
    each translation DOF, with dA = R dθ dz on the cylinder of the wall's radius R. Each wall
    face is integrated over its part inside the rectangle (3 × 3 Gauss points on each of at most
    two angular pieces, exact for the quadratic faces), so K_s is continuous in the patch's
    edges. Raises FEInputError on a family without a wall (the beam) or for a patch off the wall."""
    geo = _wall_geometry(model)
    patch = region.patch
    start = patch.azimuth_deg - 0.5 * patch.angular_width_deg
    s0 = (geo.theta0 - start) % 360.0  # element start, from the patch's start edge
    dth, dz = geo.dtheta, geo.dz
    lo_z = np.clip((patch.z_centre - 0.5 * patch.z_length - geo.z0) / dz, 0.0, 1.0)
    hi_z = np.clip((patch.z_centre + 0.5 * patch.z_length - geo.z0) / dz, 0.0, 1.0)
    # the arc [0, w] and its copy [360, 360 + w] against the face's [s0, s0 + dθ], as fractions
    pieces = [(np.clip((k * 360.0 - s0) / dth, 0.0, 1.0),
               np.clip((k * 360.0 + patch.angular_width_deg - s0) / dth, 0.0, 1.0)) for k in (0, 1)]
    rows, cols, vals = [], [], []
    for lo_t, hi_t in pieces:
        area = (hi_t - lo_t) * (hi_z - lo_z)
        hit = np.flatnonzero(area > 0.0)
        if hit.size == 0:
            continue
        jac = area[hit] * geo.radius * np.radians(dth[hit]) * dz[hit]  # physical area of the piece, m²
        weights = _GW[None, :] * jac[:, None]
        whole = area[hit] == 1.0  # a face inside the rectangle: its shape functions at the Gauss points are known
        n_face = geo.whole_face.shape[1]
        s = np.empty((hit.size, n_face, n_face))
        s[whole] = np.einsum("eq,qa,qb->eab", weights[whole], geo.whole_face, geo.whole_face)
        # a face cut by an edge: Gauss points of the covered sub-rectangle, face coordinates [−1, 1]²
        cut = hit[~whole]
        if cut.size:
            fu = lo_t[cut, None] + (hi_t - lo_t)[cut, None] * _GU
            fv = lo_z[cut, None] + (hi_z - lo_z)[cut, None] * _GV
            n = geo.shapes(2.0 * fu.ravel() - 1.0, 2.0 * fv.ravel() - 1.0).reshape(cut.size, _GU.size, -1)
            s[~whole] = np.einsum("eq,eqa,eqb->eab", weights[~whole], n, n)
        f = geo.faces[hit]
        for d in range(3):
            rows.append(np.broadcast_to((f * model.dofs_per_node + d)[:, :, None], s.shape).ravel())
            cols.append(np.broadcast_to((f * model.dofs_per_node + d)[:, None, :], s.shape).ravel())
            vals.append(s.ravel())
    if not rows:
        raise FEInputError(f"attachment region {region.describe()} covers no wall of the {model.family} mesh; "
                           "allowed: a patch overlapping the tube's wall")
    k_s = sp.coo_matrix((region.stiffness * np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                        shape=(model.n_dof, model.n_dof)).tocsr()
    return 0.5 * (k_s + k_s.T)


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
    """``"base"`` → :class:`BaseRegion`; ``"side"`` → :class:`SidePatch` (params as its
    fields); a missing or unknown field is FEInputError naming it."""
    require(isinstance(kind, str) and kind in ("base", "side"), "attachment", kind, "'base' or 'side'")
    cls = BaseRegion if kind == "base" else SidePatch
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for name in params:
        require(name in fields, f"attachment.{name}", params[name], f"a field of a {kind} region: {sorted(fields)}")
    for name, f in fields.items():
        missing = f.default is dataclasses.MISSING and name not in params
        require(not missing, f"attachment.{name}", None, f"a number (a {kind} region needs {name})")
    return cls(**params)


def partition(model: FEModel, region, point=(0.0, 0.0, 0.0)) -> Partition:
    """Eliminate the region DOF exactly (RBE2 slaving to A at ``point``, body frame, m) and
    return the Eq 11 blocks; an :class:`ElasticPatch` eliminates nothing and adds its springs
    to A. Raises FEInputError if the region catches no node or no wall, or ``point`` is not 3
    finite numbers."""
    try:
        p = np.asarray(point, dtype=float)
    except (TypeError, ValueError):
        p = np.array([])
    require(p.shape == (3,) and bool(np.all(np.isfinite(p))), "point", point, "A's 3 finite coordinates (m)")
    point = p
    if isinstance(region, ElasticPatch):
        k_s = wall_springs(model, region)
        g = rigid_body_field(model.mesh.points, model.dofs_per_node, point)
        k_s_g = k_s @ g
        none = np.zeros(0, dtype=np.int64)
        return Partition(np.arange(model.n_dof), none, none, np.zeros((0, 6)), (model.K + k_s).tocsr(), -k_s_g,
                         g.T @ k_s_g, model.M, np.zeros((model.n_dof, 6)), np.zeros((6, 6)))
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
