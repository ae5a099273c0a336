"""Meshes of the hollow cylinder: coordinates and connectivity only (no physics).

A :class:`Mesh` holds node coordinates (body frame, m) and cell connectivity in meshio's node
order for its cell type. One module per model: ``beam`` (line2 along the axis), ``shell``
(mid-surface), ``solid`` (through the wall).
"""

from fem.mesh.base import Mesh

__all__ = ["Mesh"]
