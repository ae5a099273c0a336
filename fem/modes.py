"""Fixed-interface (cantilever) modes and the rigid-elastic coupling, thesis Eq 11–13.

With the interior DOF ``I`` and the attachment point A (6 DOF, body frame, about A; see
:mod:`fem.attachment`):

- Eq 12: U_I = Φ_E q_A + Φ_R U_A with K_II Φ_E = M_II Φ_E ω², Φ_Eᵀ M_II Φ_E = I, and the
  constraint modes Φ_R = −K_II⁻¹ K_IA (for a rigid interface and for an elastic patch, whose
  springs alone hold the body: the rigid-body motions about A);
- Eq 13: M_AE = Φ_Eᵀ M_II Φ_R + Φ_Eᵀ M_IA (n × 6; kg^½, kg^½·m),
  M_AR = Φ_Rᵀ M_II Φ_R + M_AI Φ_R + Φ_Rᵀ M_IA + M_AA (6 × 6; kg, kg·m, kg·m²),
  ω² = Φ_Eᵀ K_II Φ_E (rad²/s²).

Degenerate pairs (bending pairs, ovalling pairs of the axisymmetric tube) are rotated within
their span to a deterministic orientation, then each mode's sign is fixed (largest-magnitude
component positive, :func:`modal_data.mode_signs`), so results repeat across machines.
"""

from dataclasses import dataclass, replace

import numpy as np

from fem.attachment import BaseRegion, ElasticPatch, Partition, partition
from fem.errors import require
from fem.mesh import Mesh
from fem.mesh.solid import interpolation
from fem.model import FEModel, rigid_body_field
from fem.solver import BLOCK_SIZE, Factor, factorize, lowest_modes, restricted_ordering
from modal_data import degenerate_groups, effective_mass_fraction, mode_signs
from modal_data.mac import PAIR_RTOL, SIGN_TIE_RTOL
from modal_data.mode_types import classify_modes

MAX_MODES = 100  # twice the pipeline's largest n_modes: the reference of its convergence estimate


@dataclass(frozen=True)
class CantileverModes:
    """Result of :func:`cantilever_modes` (SI units; DOF order tx ty tz rx ry rz about A)."""

    model: FEModel
    region: object
    point: np.ndarray  # A in the body frame, m
    part: Partition
    omega2: np.ndarray  # (n,) rad²/s², Eq 13 diagonal
    phi_E: np.ndarray  # (n_I, n), M_II-orthonormal
    phi_R: np.ndarray  # (n_I, 6)
    M_AE: np.ndarray  # (n, 6)
    M_AR: np.ndarray  # (6, 6)
    mode_types: tuple
    factor_method: str
    factor: object = None  # the fem.solver.Factor of K_II when asked for (keep_factor), else None

    @property
    def n_modes(self) -> int:
        return self.omega2.size

    @property
    def omega_rad_s(self) -> np.ndarray:
        return np.sqrt(self.omega2)

    @property
    def frequencies_hz(self) -> np.ndarray:
        return self.omega_rad_s / (2.0 * np.pi)

    @property
    def effective_mass_fraction(self) -> np.ndarray:
        """(n, 6): effective mass (diagonal of M_AE,kᵀ M_AE,k) as a fraction of M_AR's diagonal."""
        return effective_mass_fraction(self.M_AE, self.M_AR)["per_mode"]

    def leading(self, n_modes: int) -> "CantileverModes":
        """The first ``n_modes`` modes, the rest of the result unchanged: what a solve for
        n_modes returns (each solve orients a degenerate pair whole before cutting it)."""
        require(isinstance(n_modes, (int, np.integer)) and 1 <= n_modes <= self.n_modes, "n_modes", n_modes,
                f"an integer in 1..{self.n_modes} (the modes solved)")
        return replace(self, omega2=self.omega2[:n_modes], phi_E=self.phi_E[:, :n_modes], M_AE=self.M_AE[:n_modes],
                       mode_types=self.mode_types[:n_modes])

    def expand(self, vectors: np.ndarray, a_part: np.ndarray) -> np.ndarray:
        """Interior vectors (n_I × k) plus A motions (6 × k) → node arrays (k, n_nodes, dpn)."""
        full = np.zeros((self.model.n_dof, vectors.shape[1]))
        full[self.part.interior] = vectors
        full[self.part.region_dofs] = self.part.G_region @ a_part
        return full.T.reshape(vectors.shape[1], self.model.mesh.n_nodes, self.model.dofs_per_node)

    def node_shapes(self):
        """(Φ_E, Φ_R) at every node: (n, n_nodes, dpn) and (6, n_nodes, dpn); region nodes carry
        zero for Φ_E (A clamped) and the slaved rigid motion for Φ_R."""
        return (self.expand(self.phi_E, np.zeros((6, self.n_modes))),
                self.expand(self.phi_R, np.eye(6)))


@dataclass(frozen=True)
class ModeSeed:
    """The leading modes of a solve on one solid mesh (:mod:`fem.mesh.solid`) at its nodes,
    ``shapes`` (b, n_nodes, 3; zero on a clamped region), to start the same problem's solve on
    another mesh of the body (``start`` of :func:`cantilever_modes`): small to pickle, unlike the
    model it came from."""

    mesh: Mesh
    shapes: np.ndarray

    @classmethod
    def of(cls, res: "CantileverModes", n_modes: int = BLOCK_SIZE) -> "ModeSeed":
        """The first ``n_modes`` (at most a block of the eigen solver's) of ``res``."""
        require(res.model.mesh.cell_type == "hexahedron20", "mesh", res.model.mesh.cell_type,
                "a solid (hexahedron20) mesh of fem.mesh.solid")
        n = min(n_modes, res.n_modes)
        return cls(res.model.mesh, res.expand(res.phi_E[:, :n], np.zeros((6, n))))

    def on(self, mesh: Mesh) -> np.ndarray:
        """The shapes interpolated to ``mesh``'s nodes (:func:`fem.mesh.solid.interpolation`), as
        its node-major DOF vectors (3 n_nodes × b)."""
        w = interpolation(self.mesh, mesh.points)
        return np.stack([(w @ s).ravel() for s in self.shapes], axis=1)


def rigid_elastic_coupling(part: Partition, phi_E: np.ndarray, phi_R: np.ndarray):
    """Eq 13: (M_AE, M_AR) from the partitions, the cantilever modes and the constraint modes."""
    m_ii_phi_r = part.M_II @ phi_R
    m_ae = phi_E.T @ (m_ii_phi_r + part.M_IA)
    m_ar = phi_R.T @ m_ii_phi_r + part.M_IA.T @ phi_R + phi_R.T @ part.M_IA + part.M_AA
    return m_ae, 0.5 * (m_ar + m_ar.T)


def orient_pairs(omega2: np.ndarray, phi: np.ndarray, m_ae: np.ndarray):
    """Rotate each degenerate pair to a deterministic orientation: the pair's coupling row is
    made to vanish in the first direction where the pair couples at all (so a bending pair
    splits into bending about t1 and about t2); uncoupled pairs by their largest DOF."""
    phi, m_ae = phi.copy(), m_ae.copy()
    for group in degenerate_groups(np.sqrt(omega2)):
        if len(group) != 2:
            continue
        k = group[0]
        pair = slice(k, k + 2)
        c = m_ae[pair]
        scale = np.abs(c).max(axis=0)
        if scale.max() > 1e-6 * np.abs(m_ae).max():
            j = int(np.argmax(scale > 1e-3 * scale.max()))
            a, b = c[0, j], c[1, j]
        else:
            # the pair's energy is equal at every node around the axis: take the first DOF
            # within round-off of the largest, so the choice does not depend on round-off
            e = (phi[:, pair] ** 2).sum(axis=1)
            d = int(np.argmax(e >= (1.0 - SIGN_TIE_RTOL) * e.max()))
            a, b = phi[d, k + 1], -phi[d, k]  # makes the second mode vanish at DOF d
        # rotation making mode 0's component (a, b)·(cos, sin) zero in direction j
        t = np.arctan2(-a, b)
        rot = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
        phi[:, pair] = phi[:, pair] @ rot
        m_ae[pair] = rot.T @ m_ae[pair]
    return phi, m_ae


def _fix_signs(phi: np.ndarray, m_ae: np.ndarray):
    """The modal-data sign rule (largest-magnitude component positive, near-ties to the lowest
    index), applied to Φ_E and its M_AE rows together."""
    s = mode_signs(phi, mode_axis=1)
    return phi * s, m_ae * s[:, None]


def cantilever_modes(model: FEModel, region=None, n_modes: int = 10, point=(0.0, 0.0, 0.0),
                     dense: bool = False, factor_method: str = "auto", ordering=None,
                     keep_factor: bool = False, factor: Factor | None = None,
                     tol_factor: float = 1.0, start: np.ndarray | None = None) -> CantileverModes:
    """Fixed-interface normal modes of ``model`` clamped at A (Eq 11–13).

    Parameters
    ----------
    model : the assembled body (:func:`fem.model.build_model`), body frame, SI units.
    region : the attachment region joined rigidly to A (default :class:`~fem.attachment.BaseRegion`,
        the base face z = 0).
    n_modes : modes wanted, 1..MAX_MODES (100) and below the free DOF count (a degenerate pair
        cut by it is returned whole).
    point : A in the body frame (m).
    dense : solve with LAPACK (small models; allows every mode).
    factor_method : :func:`fem.solver.factorize` method (``auto``: the fastest installed; with
        MKL, mixed precision on a large K_II and double where single precision refuses, the
        result's ``factor_method`` saying which).
    ordering : a :func:`fem.solver.fill_ordering` of K_II's pattern to reuse (the same region
        kind on the same mesh), or of the model's K, which a clamped region's K_II is a principal
        sub-pattern of (:func:`fem.solver.restricted_ordering` then restricts it to the interior DOF).
    keep_factor : return the factorization of K_II with the modes (for further solves with it;
        a mixed-precision one refines each solve to double accuracy, which suits the few
        multi-column solves of :func:`fem.reduced.spring_step_responses`).
    factor : a factorization of this K_II to reuse (a kept factor of the same model, region and
        point), instead of factorizing.
    tol_factor : loosens the eigen solve's stop tolerance by this factor
        (:func:`fem.solver.lowest_modes`; 1: the modal sets' accuracy).
    start : (model.n_dof, b) approximations of the modes (e.g. another mesh level's,
        :func:`fem.mesh.solid.interpolation`), their interior rows the start block of the eigen
        solve (:func:`fem.solver.lowest_modes`): fewer block steps, the same stop test.

    Returns
    -------
    CantileverModes: frequencies (Hz), Φ_E (M_II-orthonormal, m·kg^-½ / rad·kg^-½), Φ_R, the
    Eq 13 coupling M_AE (n_modes × 6) and rigid mass M_AR (6 × 6) about A in the body frame,
    DOF order (tx, ty, tz, rx, ry, rz), and the mode types."""
    region = region if region is not None else BaseRegion()
    part = partition(model, region, point)
    n_free = part.interior.size
    require(isinstance(n_modes, (int, np.integer)) and not isinstance(n_modes, bool), "n_modes", n_modes, "an integer")
    if dense:
        require(1 <= n_modes <= n_free, "n_modes", n_modes, f"1 <= n_modes <= {n_free} (free DOFs)")
    else:
        require(1 <= n_modes <= min(MAX_MODES, n_free - 1), "n_modes", n_modes,
                f"1 <= n_modes <= {min(MAX_MODES, n_free - 1)} (at most {MAX_MODES}, fewer than the {n_free} free DOFs)")
    if ordering is not None and ordering[1].size == model.n_dof > n_free:
        ordering = restricted_ordering(ordering, part.interior)
    factor = factor or factorize(part.K_II, factor_method, model.dofs_per_node, ordering)
    # A degenerate pair cut by n_modes is solved with its partner, so that it is oriented as a pair.
    omega2, phi = lowest_modes(part.K_II, part.M_II, n_modes, factor=factor, dense=dense,
                               group_rtol=(1.0 + PAIR_RTOL) ** 2 - 1.0, tol_factor=tol_factor,
                               start=None if start is None else start[part.interior])
    if isinstance(region, ElasticPatch):
        # K G = 0 (a rigid motion strains nothing), so Φ_R = (K + K_s)⁻¹ K_s G = G exactly: no
        # solve, whose round-off a soft patch's nearly singular K_II would amplify
        phi_r = rigid_body_field(model.mesh.points, model.dofs_per_node, point)
    else:
        phi_r = -factor.solve(np.asarray(part.K_IA))
    m_ae, m_ar = rigid_elastic_coupling(part, phi, phi_r)
    phi, m_ae = orient_pairs(omega2, phi, m_ae)
    phi, m_ae = _fix_signs(phi[:, :n_modes], m_ae[:n_modes])
    omega2 = omega2[:n_modes]
    return CantileverModes(model, region, np.asarray(point, float), part, omega2, phi, phi_r,
                           m_ae, m_ar, classify_modes(m_ae, m_ar), factor.method, factor if keep_factor else None)
