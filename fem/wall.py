"""The outer wall of a body's mesh as element faces with their shape functions: what the
elastic attachment (:func:`fem.attachment.wall_springs`) integrates its springs over. Each
element family with a wall names its function here in its :class:`fem.model.ElementFamily`
record (``wall_faces``); a family without one (the beam, a line on the axis) has None.

A function takes the mesh and the body and returns :class:`WallFaces`.
"""

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fem.body import HollowCylinder
from fem.element.hex20 import shape_functions as hex20_shapes
from fem.element.mindlin_shell import shape_functions as quad9_shapes
from fem.mesh import Mesh
from fem.mesh.node_order import HEX20_NATURAL_COORDS


@dataclass(frozen=True)
class WallFaces:
    """The faces forming the outer wall.

    nodes : (n_faces, n_face_nodes) global node indices of each face.
    shapes : ``shapes(u, v)`` → (q, n_face_nodes), the face's shape functions at face coordinates
        u (along θ) and v (along z) in [−1, 1].
    corners : the face-node columns at (u, v) = (−1, −1), (+1, −1), (−1, +1).
    radius : the wall's radius (m), on which dA = R dθ dz."""

    nodes: np.ndarray
    shapes: Callable
    corners: tuple
    radius: float


# The hex20's outer face: its local nodes at ξ = +1, which is r = ro (ξ → r, η → θ, ζ → z; fem.mesh.solid).
_HEX20_FACE = np.flatnonzero(HEX20_NATURAL_COORDS[:, 0] == 1)


def _hex20_face_shapes(u, v):
    """Shape functions (q, 8) of the outer face at face coordinates u = η (θ), v = ζ (z)."""
    return hex20_shapes(np.column_stack([np.ones_like(u), u, v]))[0][:, _HEX20_FACE]


def _quad9_shapes(u, v):
    """Shape functions (q, 9) of the shell's quad9 at u = ξ (θ), v = η (z)."""
    return quad9_shapes(u, v)[0]


def solid_wall(mesh: Mesh, body: HollowCylinder) -> WallFaces:
    """The hex20 faces at r = ro of the solid mesh (fem.mesh.solid)."""
    faces = mesh.cells[:, _HEX20_FACE]
    r = np.hypot(*mesh.points[faces[:, 0], :2].T)
    faces = faces[r >= r.max() - 1e-6 * r.max()]
    corners = tuple(int(np.flatnonzero(_HEX20_FACE == k)[0]) for k in (1, 2, 5))
    return WallFaces(faces, _hex20_face_shapes, corners, body.ro)


def shell_wall(mesh: Mesh, body: HollowCylinder) -> WallFaces:
    """Every quad9 of the shell mesh (fem.mesh.shell), on the mid-surface radius."""
    return WallFaces(mesh.cells, _quad9_shapes, (0, 1, 3), body.mid_radius)
