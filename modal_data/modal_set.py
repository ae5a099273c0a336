"""The modal set: the typed object that crosses from the FE stage to the dynamics.

Conventions (restated in every file written, key ``conventions``):

- DOF order of coupling columns and of M_AR: a subset of (tx, ty, tz, rx, ry, rz), named in
  ``coupling.columns``; translations in m, rotations in rad.
- Frame: the body frame of the set (t3 along the telescope axis, base face at z = 0) unless
  ``coupling.frame`` says otherwise; ``coupling.point`` names the point the coupling is about
  (``A`` = the attachment point, ``B*`` = the system centre of mass) with its coordinates.
- Normalization: Φ_Eᵀ M_II Φ_E = I (generalized mass 1 kg·m²/… per mode, stored explicitly).
- Units (SI): frequencies_hz in Hz, omega_rad_s in rad/s, generalized_stiffness = ω² in 1/s²
  for unit modal mass; M_AE columns in kg^½ (translations) and kg^½·m (rotations);
  M_AR in kg, kg·m, kg·m²; mode shapes Φ in m·kg^-½ (translations), rad·kg^-½ (rotations).
"""

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from brm_kernel.errors import require

SCHEMA_NAME = "brm.modal_set"
SCHEMA_VERSION = 1
DOF_NAMES = ("tx", "ty", "tz", "rx", "ry", "rz")


# The range of the thesis's "flexibility factor" (it used 0.1) that every CLI, the config and
# ModalSet.with_frequency_scale accept: ω² stays finite and the dynamics' step sizes sane.
FREQUENCY_SCALE_RANGE = (1e-3, 1e3)
FREQUENCY_SCALE_ALLOWED = f"a number {FREQUENCY_SCALE_RANGE[0]:g}..{FREQUENCY_SCALE_RANGE[1]:g}"


def frequency_scale_ok(scale) -> bool:
    """Whether ``scale`` is a real number in :data:`FREQUENCY_SCALE_RANGE`."""
    lo, hi = FREQUENCY_SCALE_RANGE
    return isinstance(scale, (int, float, np.floating)) and not isinstance(scale, bool) and lo <= scale <= hi


@dataclass(frozen=True)
class Coupling:
    """Where and how M_AE is given: about ``point`` (label + coordinates in ``frame``, m),
    with the columns ``columns`` (subset of DOF_NAMES, in this order)."""

    point: str = "A"
    coordinates: tuple = (0.0, 0.0, 0.0)
    frame: str = "body"
    columns: tuple = DOF_NAMES


@dataclass(frozen=True)
class ModeShapes:
    """Node-level arrays of an FE set (absent for the thesis set).

    phi_E: (n_modes, n_nodes, n_comp) — cantilever modes at every node, zero at fixed DOF;
    phi_R: (6, n_nodes, n_comp) — the constraint modes Φ_R = −K_II⁻¹ K_IA expanded to nodes
    (a rigid attachment makes them the rigid-body motions about A);
    n_comp = the element family's DOF per node, recorded as ``mesh.dofs_per_node``: 6 (tx ty tz
    rx ry rz) for the beam and the shell, 3 (tx ty tz) for the solid."""

    points: np.ndarray  # (n_nodes, 3), m, body frame
    cells: np.ndarray  # (n_elements, nodes_per_element), meshio order
    cell_type: str
    phi_E: np.ndarray
    phi_R: np.ndarray


@dataclass(frozen=True)
class ModalSet:
    """One body × one model: cantilever frequencies, coupling and (for FE sets) shapes."""

    name: str  # "<body>.<model>", e.g. "transmitter.solid"
    body: str
    model: str  # the element family ("beam", "shell", "solid", …; = mesh["family"]), "thesis" or "craig_bampton"
    source: str  # "fem" | "thesis"
    frequencies_hz: np.ndarray  # (n,)
    generalized_mass: np.ndarray  # (n,)
    generalized_stiffness: np.ndarray  # (n,) = ω² for unit generalized mass
    M_AE: np.ndarray  # (n, len(coupling.columns))
    M_AR: np.ndarray | None  # (6, 6) about coupling.point, or None where the source gives none
    mode_types: tuple  # per mode: "bending_t1", "bending_t2", "torsion", "axial", "shell", ...
    coupling: Coupling = field(default_factory=Coupling)
    effective_mass_fraction: dict = field(default_factory=dict)  # {"per_mode": (n,6), "cumulative": (n,6)}
    geometry: dict = field(default_factory=dict)
    material: dict = field(default_factory=dict)
    mesh: dict = field(default_factory=dict)  # family, level, counts, n_nodes, n_elements, n_dof, dofs_per_node
    attachment: dict = field(default_factory=dict)  # region definition, point A, interface DOF table
    checks: dict = field(default_factory=dict)  # name -> {"value", "limit", "passed"}
    provenance: dict = field(default_factory=dict)
    shapes: ModeShapes | None = None

    @property
    def n_modes(self) -> int:
        return int(self.frequencies_hz.shape[0])

    @property
    def omega_rad_s(self) -> np.ndarray:
        return 2.0 * np.pi * self.frequencies_hz

    def with_frequency_scale(self, scale: float) -> "ModalSet":
        """The set with every ω multiplied by ``scale`` (the thesis's "flexibility factor": it
        divided the NASTRAN frequencies by ten, scale = 0.1, to get Figure 13) and nothing
        else changed: shapes, couplings and masses stay as computed. Provenance records it.
        ``scale`` in :data:`FREQUENCY_SCALE_RANGE` (else ModalDataError)."""
        require(frequency_scale_ok(scale), "frequency scale", scale, FREQUENCY_SCALE_ALLOWED)
        return dataclasses.replace(
            self, frequencies_hz=self.frequencies_hz * scale,
            generalized_stiffness=self.generalized_stiffness * scale**2,
            provenance={**self.provenance, "frequency_scale": float(scale)})
