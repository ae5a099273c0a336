"""The FE matrices of a solid body in the form Exudyn's ``FEMinterface`` takes (``.exudyn.npz``).

Source document: Exudyn's ``exudyn/FEM.py`` (``FEMinterface``: ``nodes['Position']`` (n, 3),
``massMatrix`` / ``stiffnessMatrix`` as scipy CSR on 3 DOF per node, node-major, x y z
interleaved; ``ComputeHurtyCraigBamptonModes(boundaryNodesList, nEigenModes, computationMode)``;
``ObjectFFRFreducedOrderInterface``) and the Exudyn docs "Model order reduction and component
mode synthesis". A modal set does not hold K and M, so this file comes from the FE model
(``pipeline.py --export exudyn`` hands them over: fem → application → modal_data).

File: a plain NPZ (no pickle; Exudyn's own ``SaveToFile`` NPZ needs ``allow_pickle``):
``points`` (n, 3) m in the body frame; ``K_data, K_indices, K_indptr`` and ``M_data,
M_indices, M_indptr`` (CSR, shape (3n, 3n); N/m and kg); ``interface_nodes`` (0-based node
indices of the attachment region, which an RBE2 joins to A); ``point_a`` (3,) m; ``name``.
:func:`fem_interface` builds the ``FEMinterface`` from it (extra ``interop``: exudyn).

Units SI. What it cannot carry: beam and shell models (6 DOF per node: FEMinterface's nodes
carry 3 translations), the element connectivity and surface (a user meshing for rendering adds
them), our mode shapes (Exudyn recomputes its own Hurty/Craig–Bampton basis).
"""

from pathlib import Path

import numpy as np

from brm_kernel.atomic import replace_file
from brm_kernel.errors import ModalDataError, require
from modal_data.io import npz_bytes

DOFS_PER_NODE = 3


def write_fe_matrices(path, *, name: str, K, M, points, interface_nodes, point_a, dofs_per_node: int) -> Path:
    """Write the file of the module doc: ``K``, ``M`` sparse (3n, 3n), ``points`` (n, 3) m,
    ``interface_nodes`` 0-based, ``point_a`` (3,) m; refuses ``dofs_per_node`` ≠ 3."""
    require(dofs_per_node == DOFS_PER_NODE, f"{name}: dofs_per_node", dofs_per_node,
            "3 (Exudyn's FEMinterface takes 3 translational DOF per node: the solid model only)")
    import scipy.sparse as sp  # on use: the format registry is read by every command

    points = np.asarray(points, float)
    n = points.shape[0]
    arrays = {"points": points, "interface_nodes": np.asarray(interface_nodes, np.int64),
              "point_a": np.asarray(point_a, float), "name": np.array(name)}
    for key, a in (("K", K), ("M", M)):
        a = sp.csr_matrix(a)
        require(a.shape == (3 * n, 3 * n), key, a.shape, f"({3 * n}, {3 * n}) for {n} nodes × 3 DOF")
        a.sort_indices()
        arrays.update({f"{key}_data": a.data.astype(np.float64), f"{key}_indices": a.indices.astype(np.int64),
                       f"{key}_indptr": a.indptr.astype(np.int64)})
    return replace_file(path, npz_bytes(arrays))


def write_set(modal_set, out_dir, *, damping_ratio=None, fe_matrices=None) -> list[Path]:
    """The format registry's writer (modal_data.formats.Format.write): ``<name>.exudyn.npz`` of
    the FE model ``fe_matrices`` (``fem.modal_export.fe_matrices``) behind ``modal_set``."""
    return [write_fe_matrices(Path(out_dir) / f"{modal_set.name}.exudyn.npz", name=modal_set.name, **fe_matrices)]


def read_fe_matrices(path) -> dict:
    """The arrays of a file written by :func:`write_fe_matrices`, with ``K`` and ``M`` as CSR."""
    import scipy.sparse as sp

    try:
        with np.load(path, allow_pickle=False) as d:
            out = {k: d[k] for k in d.files}
    except (OSError, ValueError) as e:
        raise ModalDataError("file", f"not a readable .exudyn.npz ({e})", file=path) from None
    n = 3 * out["points"].shape[0]
    for key in ("K", "M"):
        out[key] = sp.csr_matrix((out.pop(f"{key}_data"), out.pop(f"{key}_indices"), out.pop(f"{key}_indptr")),
                                 shape=(n, n))
    return out


def fem_interface(path):
    """An ``exudyn.FEM.FEMinterface`` holding the file's nodes, M, K and the interface node
    set (``nodeSets[0]``, name ``A``): ready for ``ComputeHurtyCraigBamptonModes([
    fem.nodeSets[0]['nodeNumbers']], n, computationMode=HCBstaticModeSelection.RBE2)``."""
    try:
        from exudyn.FEM import FEMinterface
    except ImportError:
        raise ModalDataError("exudyn", "is not installed; pip install exudyn (the field's FFRF/CMS code)") from None
    d = read_fe_matrices(path)
    fem = FEMinterface()
    fem.nodes = {"Position": d["points"]}
    fem.massMatrix, fem.stiffnessMatrix = d["M"], d["K"]
    fem.nodeSets = [{"name": "A", "nodeNumbers": d["interface_nodes"].tolist(), "type": "boundary"}]
    return fem
