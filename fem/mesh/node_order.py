"""Local node orders of the cell types, as the natural coordinates of each local node.

One convention for meshes and elements alike: meshio's, which is VTK's and, for the 20-node
hexahedron, Abaqus/CalculiX C3D20's. A mesh builds its connectivity from these (grid offset of
node a = natural coordinate + 1); an element evaluates its shape functions at them.
"""

import numpy as np

# meshio "hexahedron20": corners 0–7, then the mid-edge nodes of edges 0-1, 1-2, 2-3, 3-0,
# 4-5, 5-6, 6-7, 7-4, 0-4, 1-5, 2-6, 3-7; columns (ξ, η, ζ).
HEX20_NATURAL_COORDS = np.array([
    [-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
    [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1],
    [0, -1, -1], [1, 0, -1], [0, 1, -1], [-1, 0, -1],
    [0, -1, 1], [1, 0, 1], [0, 1, 1], [-1, 0, 1],
    [-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0],
], dtype=float)

# meshio "quad9": corners 0–3 counter-clockwise, mid-sides 4 (0–1), 5 (1–2), 6 (2–3), 7 (3–0),
# centre 8; columns (ξ, η).
QUAD9_NATURAL_COORDS = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1), (0, -1), (1, 0), (0, 1), (-1, 0), (0, 0)],
                                dtype=float)
