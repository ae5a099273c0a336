"""Rayleigh–Ritz reduced model of a body on elastic attachment springs (:class:`fem.attachment.ElasticPatch`).

An elastic patch eliminates no DOF: K_II = K + K_s(p), M_II = M, K_IA = −K_s(p) G, with K and M
the free body's (assembled once) and only the springs K_s(p) of patch p changing
(:func:`fem.attachment.partition`). On a basis V (n_dof × m, M-orthonormal: Vᵀ M V = I, node-major
DOF of :mod:`fem.assembly`) the eigenproblem K_II φ = λ M φ becomes

    (K_r + S_r(p)) y = θ y,   K_r = Vᵀ K V (fixed),   S_r(p) = Vᵀ K_s(p) V,   φ ≈ V y,

an m × m dense problem; S_r only needs the rows of V on the patch's wall DOF.

Bounds (Courant–Fischer): for any basis the k-th Ritz value is an upper bound of the k-th
eigenvalue, θ_k ≥ λ_k, so a reduced frequency is never below the full solve's; it is exact (to
round-off) for a patch whose k lowest modes lie in span V, and its error is second order in the
modes' distance to span V (the Ritz vectors' error is first order). Nothing here bounds θ_k from
below at an arbitrary patch (a mode the basis misses entirely would not be seen), so a caller
checks the reduced model by a full solve where it matters (:meth:`RitzBasis.enriched` then adds
that solve's modes, after which the reduced model is exact there).

Basis: the six rigid motions G of all nodes about A (:func:`fem.model.rigid_body_field`; with G in
the basis the constraint modes Φ_R = −K_II⁻¹ K_IA, which are exactly G because K G = 0, come out
exact), the springs-free body's lowest elastic modes (:func:`springs_free_modes`), and the modes
of sampled patches (full solves), M-orthonormalized with directions dependent to RANK_RTOL dropped.
"""

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from fem.attachment import ElasticPatch, wall_springs
from fem.errors import require, require_count
from fem.model import FEModel, rigid_body_field
from fem.modes import orient_pairs
from fem.solver import factorize, lowest_modes, one_blas_thread
from modal_data.mode_types import classify_modes

# A new direction is kept when its M-norm after removing span V is above RANK_RTOL of its own.
RANK_RTOL = 1e-8
# Shift σ (rad²/s²) of the springs-free solve, K + σ M being singular at σ = 0 (the rigid motions):
# (2π · 1 Hz)², below the tube's first elastic free-free mode (32 Hz on the transmitter).
SPRINGS_FREE_SHIFT = (2.0 * np.pi) ** 2


def _m_orthonormal(x: np.ndarray, m: sp.spmatrix, v: np.ndarray | None = None) -> np.ndarray:
    """The columns of ``x`` made M-orthonormal and M-orthogonal to the M-orthonormal ``v`` (two
    passes of block Gram–Schmidt in the M inner product), dropping directions whose M-norm falls
    below RANK_RTOL of their own once span ``v`` and the other columns are removed (and zero
    columns: e.g. the response to a step that moves no spring)."""
    norms = np.sqrt(np.einsum("ik,ik->k", x, m @ x))
    x = x[:, norms > 0.0] / norms[norms > 0.0]
    for _ in range(2):
        if v is not None:
            x = x - v @ (v.T @ (m @ x))
        c = x.T @ (m @ x)
        w, u = np.linalg.eigh(0.5 * (c + c.T))
        keep = w > RANK_RTOL**2
        x = x @ (u[:, keep] / np.sqrt(w[keep]))
    return x


def springs_free_modes(model: FEModel, n_modes: int, factor_method: str = "auto", ordering=None) -> np.ndarray:
    """The lowest ``n_modes`` elastic modes of the free body (K φ = λ M φ, the six rigid motions
    excluded), M-orthonormal, (n_dof × n_modes): one factorization of K + σ M (σ =
    SPRINGS_FREE_SHIFT) and a Lanczos solve (one use of the factor: ``auto``'s mixed precision
    applies, with its fallback). ``ordering``: a :func:`fem.solver.fill_ordering` of
    K's pattern to reuse (K + σ M has it: M couples the DOF of element node pairs as K does)."""
    n_modes = require_count("n_modes", n_modes, 1)
    shifted = (model.K + SPRINGS_FREE_SHIFT * model.M).tocsr()
    factor = factorize(shifted, factor_method, model.dofs_per_node, ordering)
    _, phi = lowest_modes(shifted, model.M, n_modes + 6, factor=factor)
    return phi[:, 6:]


def spring_step_responses(modes, steps) -> np.ndarray:
    """K_II⁻¹ (K_s(b) − K_s(a)) Φ_E for each pair (a, b) of ``steps`` (ElasticPatch regions of
    ``modes``' model, a small step apart), (n_dof × len(steps) · n_modes), with the factor of
    K_II that ``modes`` (:func:`fem.modes.cantilever_modes` of an ElasticPatch, ``keep_factor``)
    kept: the static part of the modes' first-order change from patch a to patch b, which the
    modes themselves and the springs-free modes do not hold (the wall's local deformation at
    the patch's edges). Added to a basis with the modes, it removes most of the Ritz values'
    error at nearby patches (the rest is the inertia part of the change, (K_II − λ M)⁻¹ against
    K_II⁻¹)."""
    require(modes.factor is not None, "modes.factor", None, "cantilever_modes(..., keep_factor=True)")
    require(isinstance(modes.region, ElasticPatch), "modes.region", modes.region, "an ElasticPatch")
    loads = [(wall_springs(modes.model, b) - wall_springs(modes.model, a)) @ modes.phi_E for a, b in steps]
    return modes.factor.solve(np.hstack(loads))


@dataclass(frozen=True)
class RitzModes:
    """Result of :meth:`RitzBasis.modes` (SI units; A's DOF order tx ty tz rx ry rz, body frame):
    the Ritz values ω² (rad²/s², upper bounds of the full solve's), the Ritz vectors' coefficients
    on the basis (m × n; φ = V y, M-orthonormal), the Eq 13 coupling M_AE (n × 6) and rigid mass
    M_AR (6 × 6) about A, and the mode types (:func:`modal_data.mode_types.classify_modes`)."""

    omega2: np.ndarray
    coefficients: np.ndarray
    M_AE: np.ndarray
    M_AR: np.ndarray
    mode_types: tuple

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.sqrt(self.omega2) / (2.0 * np.pi)


@dataclass(frozen=True)
class RitzBasis:
    """An M-orthonormal basis V (n_dof × m) of ``model``'s DOF with K_r = Vᵀ K V, for elastic
    patches joined to A at ``point`` (body frame, m); ``G``: the rigid motions about A (n_dof × 6);
    ``full_solves``: the full eigen solves whose modes it holds."""

    model: FEModel
    point: tuple
    G: np.ndarray
    V: np.ndarray
    K_r: np.ndarray
    full_solves: int

    @classmethod
    def build(cls, model: FEModel, vectors=(), point=(0.0, 0.0, 0.0), full_solves: int = 0) -> "RitzBasis":
        """The basis spanning the rigid motions about ``point`` and each (n_dof × k) array of
        ``vectors`` (e.g. :func:`springs_free_modes`, the Φ_E of sampled patches), obtained with
        ``full_solves`` full eigen solves."""
        g = rigid_body_field(model.mesh.points, model.dofs_per_node, point)
        return cls(model, tuple(point), g, np.empty((model.n_dof, 0)), np.empty((0, 0)), 0).enriched(
            np.hstack([g, *vectors]), full_solves)

    @property
    def size(self) -> int:
        return self.V.shape[1]

    def enriched(self, vectors: np.ndarray, full_solves: int = 1) -> "RitzBasis":
        """This basis with the directions of ``vectors`` (n_dof × k) it lacks added, counting
        ``full_solves`` more full solves."""
        with one_blas_thread()():
            new = _m_orthonormal(np.asarray(vectors, dtype=float), self.model.M, self.V if self.size else None)
            k_new = self.model.K @ new
            k_cross = self.V.T @ k_new
            k_r = np.block([[self.K_r, k_cross], [k_cross.T, new.T @ k_new]])
        return RitzBasis(self.model, self.point, self.G, np.hstack([self.V, new]), 0.5 * (k_r + k_r.T),
                         self.full_solves + full_solves)

    def modes(self, region: ElasticPatch, n_modes: int) -> RitzModes:
        """The lowest ``n_modes`` Ritz pairs of the body on ``region``'s springs to A, with their
        Eq 13 coupling from the Ritz constraint modes R = (K_r + S_r)⁻¹ Vᵀ K_s G (M_IA = 0,
        M_AA = 0 for springs: M_AE = yᵀ R, M_AR = Rᵀ R in the M-orthonormal basis). Degenerate
        pairs are oriented as :func:`fem.modes.cantilever_modes` orients them.
        Raises FEInputError for a region that is not an ElasticPatch or for n_modes outside 1..m."""
        require(isinstance(region, ElasticPatch), "region", region, "an ElasticPatch (springs to A)")
        require(isinstance(n_modes, (int, np.integer)) and 1 <= n_modes <= self.size, "n_modes", n_modes,
                f"an integer in 1..{self.size} (the basis size)")
        k_s = wall_springs(self.model, region)
        rows = np.flatnonzero(np.diff(k_s.indptr))  # the patch's wall DOF
        v_w = self.V[rows]
        g_w = self.G[rows]
        k_ww = k_s[rows][:, rows]
        with one_blas_thread()():
            k_sv = k_ww @ v_w
            k_ii = self.K_r + 0.5 * (v_w.T @ k_sv + k_sv.T @ v_w)
            # one more Ritz value than wanted, so that a degenerate pair cut by n_modes is oriented whole
            n_solve = min(n_modes + 1, self.size)
            omega2, y = sla.eigh(k_ii, subset_by_index=[0, n_solve - 1])
            r = sla.solve(k_ii, k_sv.T @ g_w, assume_a="pos")
            m_ae, m_ar = y.T @ r, r.T @ r
        y, m_ae = orient_pairs(omega2, y, m_ae)
        m_ae, y, omega2 = m_ae[:n_modes], y[:, :n_modes], omega2[:n_modes]
        m_ar = 0.5 * (m_ar + m_ar.T)
        return RitzModes(omega2, y, m_ae, m_ar, classify_modes(m_ae, m_ar))
