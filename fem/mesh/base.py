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
