"""An assembled FE model of one body: mesh + element family → global K and M.

Element families (:class:`ElementFamily` records in the registry :data:`FAMILIES`, added by
:func:`register_family`) and their modules (each documents DOF order, signs and integration
rule). A record carries everything other modules need of a family: its mesh levels, element
matrices, DOF per node (the shapes' components, which the modal set records as
``mesh.dofs_per_node``), the rigid-mass tolerance of its self-check and its outer wall (for the
elastic attachment); a new family is its mesh and element modules plus one record:

=======  ============================  ==========================  =============
family   mesh module                   element module              DOF per node
=======  ============================  ==========================  =============
beam     fem.mesh.beam (line, 2-node)  fem.element.timoshenko_beam  6
shell    fem.mesh.shell (quad9)        fem.element.mindlin_shell    6
solid    fem.mesh.solid (hex20)        fem.element.hex20            3
=======  ============================  ==========================  =============
"""

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from fem.assembly import assemble_each, element_dofs
from fem.body import HollowCylinder
from fem.element import hex20, mindlin_shell, timoshenko_beam
from fem.errors import require
from fem.mesh import Mesh
from fem.mesh import beam as beam_mesh
from fem.mesh import shell as shell_mesh
from fem.mesh import solid as solid_mesh
from fem.wall import WallFaces, shell_wall, solid_wall


@dataclass(frozen=True)
class ElementFamily:
    """One element family: how a body is meshed for it and how its elements are integrated.

    ``make_mesh(body, **counts)`` → :class:`fem.mesh.Mesh`; ``levels``: named mesh levels →
    division counts; ``element_matrices(mesh, body, **options)`` → batched (Ke, Me), node-major
    element DOF (either may be a :class:`fem.assembly.NodeScalar`, m ⊗ I); ``dofs_per_node``: 6 (tx, ty, tz, rx, ry, rz) or 3 (tx, ty, tz);
    ``node_count(**counts)``: the mesh's node count without building it; ``row_nonzeros``: the
    nonzeros of a K row at an interior node (nodes sharing an element × DOF per node);
    ``rigid_mass_rtol``: the relative error allowed on M_AR against the exact geometry
    (:func:`fem.checks.self_checks`); ``wall_faces(mesh, body)`` → :class:`fem.wall.WallFaces`,
    the outer wall the elastic attachment acts on, or None for a family without a wall."""

    name: str
    make_mesh: Callable[..., Mesh]
    levels: Mapping[str, dict]
    element_matrices: Callable
    dofs_per_node: int
    node_count: Callable[..., int]
    row_nonzeros: int
    rigid_mass_rtol: float
    wall_faces: Callable[[Mesh, HollowCylinder], WallFaces] | None


FAMILIES: dict[str, ElementFamily] = {}
LEVEL_NAMES = ("coarse", "default", "fine")


def register_family(family: ElementFamily) -> ElementFamily:
    """Add ``family`` to :data:`FAMILIES` (after those before it). Raises ValueError for a taken
    or unusable name (it names files ``<body>.<family>`` and is listed comma-separated), DOF per
    node other than 3 (tx, ty, tz) or 6 (and rx, ry, rz), or levels other than :data:`LEVEL_NAMES`."""
    if not family.name or any(c in family.name for c in ".,/ ") or family.name in FAMILIES:
        raise ValueError(f"element family name {family.name!r} is taken or unusable (empty, or with . , / or space)")
    if family.dofs_per_node not in (3, 6) or set(family.levels) != set(LEVEL_NAMES):
        raise ValueError(f"element family {family.name!r}: dofs_per_node {family.dofs_per_node!r} (allowed: 3 or 6) "
                         f"or levels {sorted(family.levels)} (allowed: {list(LEVEL_NAMES)})")
    FAMILIES[family.name] = family
    return family


def unregister_family(name: str) -> None:
    """Remove the family ``name`` from :data:`FAMILIES` (a test's cleanup)."""
    del FAMILIES[name]


def family_names() -> tuple:
    """The registered element families' names, in registration order."""
    return tuple(FAMILIES)


# rigid_mass_rtol: the beam integrates rigid motion exactly; quadratic shells and solids with
# nodes on the arcs differ from the exact annulus by the arc-approximation error.
for _family in (
    ElementFamily("beam", beam_mesh.make_mesh, beam_mesh.LEVELS, timoshenko_beam.element_matrices,
                  timoshenko_beam.DOFS_PER_NODE, beam_mesh.node_count, 3 * 6, rigid_mass_rtol=1e-9, wall_faces=None),
    ElementFamily("shell", shell_mesh.make_mesh, shell_mesh.LEVELS, mindlin_shell.element_matrices,
                  mindlin_shell.DOFS_PER_NODE, shell_mesh.node_count, 25 * 6, rigid_mass_rtol=1e-3,
                  wall_faces=shell_wall),
    ElementFamily("solid", solid_mesh.make_mesh, solid_mesh.LEVELS, hex20.element_matrices, hex20.DOFS_PER_NODE,
                  solid_mesh.node_count, 81 * 3, rigid_mass_rtol=1e-3, wall_faces=solid_wall),
):
    register_family(_family)


@dataclass(frozen=True)
class FEModel:
    """Global stiffness K (N/m, N, N·m per DOF pair) and consistent mass M (kg, kg·m, kg·m²),
    node-major DOF numbering (see :mod:`fem.assembly`), body frame of :mod:`fem.body`."""

    family: str
    body: HollowCylinder
    mesh: Mesh
    dofs_per_node: int
    K: sp.csr_matrix
    M: sp.csr_matrix
    level: str | None = None

    @property
    def n_dof(self) -> int:
        return self.mesh.n_nodes * self.dofs_per_node


def element_family(family: str) -> ElementFamily:
    """The :class:`ElementFamily` named ``family`` (one registered in :data:`FAMILIES`)."""
    require(family in FAMILIES, "model", family, f"one of {sorted(FAMILIES)}")
    return FAMILIES[family]


def mesh_counts(family: str, level: str) -> dict:
    """The division counts of a named mesh level (chosen from the refinement study in bench/)."""
    require(level in LEVEL_NAMES, "mesh", level, f"one of {list(LEVEL_NAMES)}")
    return dict(element_family(family).levels[level])


BREAK_KEYS = ("z_breaks", "theta_breaks_deg")  # extra element-edge positions (m, deg), fem.mesh.base
# The memory estimate of a model: K and M in CSR (8-byte value + 4-byte index per nonzero) and
# a sparse Cholesky factor of about five times K.
BYTES_PER_NONZERO = 12 * (2 + 5)


def _counts(family: str, level: str, counts: dict) -> dict:
    """The level's division counts with ``counts`` (and breaks) overriding them; unknown names refused."""
    base = mesh_counts(family, level)
    unknown = sorted(set(counts) - set(base) - set(BREAK_KEYS))
    require(not unknown, f"{family} mesh count", unknown[0] if unknown else None,
            f"one of {sorted(base) + list(BREAK_KEYS)}")
    return {**base, **counts}


def usable_memory_bytes() -> int | None:
    """The memory a run may use: the smaller of the machine's physical memory and the process's
    address-space limit (RLIMIT_AS); None where neither is known."""
    import resource

    limits = []
    try:
        limits.append(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        pass
    soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    if soft != resource.RLIM_INFINITY:
        limits.append(soft)
    return min(limits) if limits else None


def model_size(family: str, level: str = "default", **counts) -> tuple[int, int]:
    """(DOF count, rough memory estimate in bytes) of ``family``'s model at ``level`` with
    ``counts`` overriding it, computed from the counts alone (nothing is allocated; breaks,
    each adding at most one division, are not counted)."""
    fam = element_family(family)
    divisions = {k: v for k, v in _counts(family, level, counts).items() if k not in BREAK_KEYS}
    n_dof = fam.node_count(**divisions) * fam.dofs_per_node
    return n_dof, n_dof * fam.row_nonzeros * BYTES_PER_NONZERO


def build_mesh(body: HollowCylinder, family: str, level: str = "default", **counts) -> Mesh:
    """Mesh ``body`` for ``family`` at a named ``level``; explicit division ``counts`` override
    the level's counts one by one, and ``z_breaks`` (m) / ``theta_breaks_deg`` (deg) add element
    edges at those positions (e.g. an attachment patch's edges, :func:`fem.attachment.patch_breaks`)."""
    return element_family(family).make_mesh(body, **_counts(family, level, counts))


def assemble_model(body: HollowCylinder, mesh: Mesh, family: str, level: str | None = None,
                   **element_options) -> FEModel:
    """Batched element matrices → global CSR K and M (summed concurrently on one pattern);
    ``element_options`` go to the family's ``element_matrices`` (studies only)."""
    fam = element_family(family)
    ke, me = fam.element_matrices(mesh, body, **element_options)
    dofs = element_dofs(mesh.cells, fam.dofs_per_node)
    k, m = assemble_each((ke, me), dofs, mesh.n_nodes * fam.dofs_per_node)
    return FEModel(family, body, mesh, fam.dofs_per_node, k, m, level)


def build_model(body: HollowCylinder, family: str, level: str = "default", **counts) -> FEModel:
    """Mesh and assemble one body.

    Parameters
    ----------
    body : the hollow cylinder (SI units, body frame of :mod:`fem.body`).
    family : a registered element family, "beam", "shell" or "solid" (:data:`FAMILIES`).
    level : named mesh level, "coarse", "default" or "fine".
    **counts : division counts overriding the level's one by one (e.g. ``n_theta=24``).

    Returns
    -------
    FEModel: global K (N/m, N, N·m) and consistent M (kg, kg·m, kg·m²), CSR, node-major DOF
    (tx, ty, tz[, rx, ry, rz]).

    >>> from fem.body import transmitter
    >>> model = build_model(transmitter(), "beam", "coarse")
    >>> model.n_dof, model.K.shape == (model.n_dof, model.n_dof)
    (66, True)
    """
    mesh = build_mesh(body, family, level, **counts)
    return assemble_model(body, mesh, family, None if counts else level)


def rigid_body_field(points: np.ndarray, dofs_per_node: int, point) -> np.ndarray:
    """Nodal DOF values (n_dof × 6) of the six unit rigid motions about ``point``:
    column j is the motion for unit DOF j of (tx, ty, tz, rx, ry, rz) at ``point``;
    u(x) = u_P + θ × (x − P), and θ itself at nodes that carry rotations."""
    r = points - np.asarray(point, dtype=float)
    n = points.shape[0]
    g = np.zeros((n, dofs_per_node, 6))
    g[:, :3, :3] = np.eye(3)
    # θ × r = −r × θ = −S(r) θ
    g[:, 0, 4], g[:, 0, 5] = r[:, 2], -r[:, 1]
    g[:, 1, 3], g[:, 1, 5] = -r[:, 2], r[:, 0]
    g[:, 2, 3], g[:, 2, 4] = r[:, 1], -r[:, 0]
    if dofs_per_node == 6:
        g[:, 3:, 3:] = np.eye(3)
    return g.reshape(n * dofs_per_node, 6)
