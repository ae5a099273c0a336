"""Several bodies joined at one free reference node, solved free-free as one FE model: the
assembled spacecraft without modal reduction, the check of the component-mode synthesis
(thesis Eq 12–25) on the same meshes.

Placement: a point ξ of body i (its body frame, m) sits at x = R_i ξ + t_i in the global
frame; nodal vectors turn with R_i (3 × 3, proper orthogonal), translations and, on 6-DOF
nodes, rotations alike (blockwise). ``fem`` knows nothing of a layout: R_i and t_i are arrays.

Joint: every body's attachment region (``region.select`` on its own mesh, body frame) is
slaved to ONE reference node at ``reference_point`` (global, m) by the exact RBE2 elimination
of :func:`fem.attachment.partition`, done in the body frame about the reference point's
body-frame position Rᵢᵀ(P − tᵢ) and then turned to global components (rigid motion is
frame-invariant, so this is the same constraint as slaving the placed mesh).

Assembled DOF, global components: body 0's interior DOF (its ``Partition.interior`` order,
node-major), body 1's, …, then the 6 reference DOF (tx, ty, tz, rx, ry, rz) about the
reference point. No boundary condition: K is singular, its null space the six rigid motions.

Free-free solve: with σ = −(2π f_σ)² < 0, K − σM is positive definite (K ⪰ 0, M ≻ 0) and
(K − σM) φ = (λ − σ) M φ has the eigenvectors of K φ = λ M φ, so the Cholesky-based Lanczos of
:mod:`fem.solver` applies unchanged and λ = (λ − σ) + σ. The six rigid roots come back at
λ ≈ 0 (to the solver tolerance times |σ|) and are checked (:data:`RIGID_ROOT_TOL_HZ`).

Solve through the reference node (:class:`InteriorFactors`): ordered (interiors b, reference
DOF A), A = K − σM = [[A_b, C], [Cᵀ, A_AA]] with A_b = diag(T_i A_II,i T_iᵀ), C_i = T_i A_IA,i
R_iᵀ (T_i the nodal turn, R_i = diag(R_i, R_i) on the six reference DOF; A_II,i, A_IA,i, A_AA,i
body components). The interior A_II,i = K_II,i − σ M_II,i depends on neither the placement nor
the reference point, so it is factored once per body and reused at every placement; what the
placement changes is the 6 × 6 Schur complement S = A_AA − Σ R_i A_IA,iᵀ A_II,i⁻¹ A_IA,i R_iᵀ
and the turns, built from six interior solves per body. A x = f is then solved exactly by block
elimination (x_A = S⁻¹ (f_A − Σ Cᵢᵀ A_b,i⁻¹ f_i), x_i = A_b,i⁻¹ (f_i − C_i x_A)) and, on the
Cholesky paths, A = F Fᵀ with F = [[T P_iᵀ L_i, 0], [Wᵀ, L_S]], W_i = L_i⁻¹ P_i A_IA,i R_iᵀ,
L_S L_Sᵀ = S: the same eigenproblem for the same Lanczos (:mod:`fem.solver`), so the same roots
to its tolerance.

Rayleigh–Ritz on the bodies' interior bases (:func:`free_free_ritz_modes`). The interior part
of a free-free mode (λ, φ) of body i, with the reference DOF at q (body components), is
u_I = G_I q + λ (K_II − λ M_II)⁻¹ F q, F = M_II G_I + M_IA (G_I: the interior's unit rigid
motions about the reference point; F: the interior's inertia load when the reference node
accelerates rigidly), plus, where λ is a cantilever eigenvalue of the body whose mode takes no
load through the joint, that cantilever mode. Expanded in the body's cantilever modes,
(K_II − λ M_II)⁻¹ F = Σ_j φ_j φ_jᵀ F / (λ_j − λ): the modes given exactly, the remainder by a
block Krylov sequence of A_II⁻¹ M_II from A_II⁻¹ F deflated of them, which has no pole below
the first cantilever eigenvalue not given and converges there, more slowly as λ nears it. So
Ψ = [each body's [Φ_E, Krylov blocks] embedded and turned, the six rigid motions G] holds the
modes well below that eigenvalue; none of it depends on the placement (body frame), so it is
built once per body (:class:`InteriorFactors`) and each placement costs a dense eigenproblem of
Ψ's size and one solve for the residuals. What is certified, per placement:

- each root: with A = K − σM, S = A⁻¹ M is self-adjoint in the M inner product, and for a Ritz
  pair (θ, φ), φᵀ M φ = 1, μ = 1/(θ − σ), the residual s = S φ − μ φ = −μ A⁻¹ (K φ − θ M φ)
  (computed as A⁻¹ (M φ) − μ φ) bounds the distance from μ to an eigenvalue of S by ‖s‖_M; for a
  cluster of Ritz values whose intervals overlap (a degenerate pair), the M-norm of the
  cluster's residual block bounds as many eigenvalues (Kahan; Parlett, The Symmetric Eigenvalue
  Problem, Thm 11.5.1), so disjoint intervals hold distinct roots; the bound on λ follows from
  λ = σ + 1/μ. It is exact arithmetic's: the round-off of A⁻¹ (M φ) puts a floor of ~5e-10 (on λ,
  relative) under it on the default meshes.
- their number (that no root was missed): by Sylvester's law of inertia and the block form
  above at a shift τ above the wanted roots, the roots of the model below τ number
  Σ_i N_i(τ) + the negative eigenvalues of the 6 × 6 Schur complement Σ_i R_i D_i(τ) R_iᵀ, where
  N_i(τ) counts body i's cantilever eigenvalues below τ (from the modes given, so τ lies below the
  highest of them) and D_i(τ) = A_AA − A_IAᵀ A_II⁻¹ A_IA at A = K − τ M depends on the placement only
  through the reference point's place in the body
  (one LU of the indefinite K_II − τ M_II per body, :meth:`InteriorFactors.dynamic_stiffness`,
  for every placement that puts the reference point at one place in the body);
  the Ritz intervals wholly below τ must be as many. This rests on the cantilever modes given
  being the lowest ones of their bodies, as every synthesis of them does."""

import math
import time
from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

from fem.attachment import BaseRegion, Partition, partition
from fem.checks import check_record
from fem.errors import require
from fem.model import FEModel, rigid_body_field
from fem.scaling import differs_only_in_density
from fem.solver import Factor, _with_partners, factorize, fill_ordering, kept_method, lowest_modes
from modal_data.mac import PAIR_RTOL

N_RIGID = 6
# Default shift frequency f_σ (Hz): well below the first elastic root (~12 Hz here) and large
# enough that K − σM is well conditioned; the rigid roots come back at ~1e-5 Hz with it.
SHIFT_HZ = 1.0
# A rigid root must come back below this (Hz) and the first elastic root above it.
RIGID_ROOT_TOL_HZ = 1e-3
ROTATION_TOL = 1e-12
# Body-frame reference points closer than this (m) are one point: the round-off of turning the
# same point into the body frame at another gimbal angle.
POINT_TOL_M = 1e-12
# free_free_ritz_modes: each elastic root certified within this distance of a root of the model,
# relative (on λ; half of it on f, which is half the truth study's round-off floor of 1e-8 on f).
RITZ_RTOL = 1e-8
KRYLOV_BLOCKS = 8  # each body's first basis: its cantilever modes and this many blocks of six
KRYLOV_MORE = 6  # blocks added to every body when a root's bound is not met
KRYLOV_MAX_BLOCKS = 28  # beyond this the placement is solved by Lanczos (free_free_modes)
# A Krylov direction whose M_II-norm after the deflation falls below this fraction of its block's
# largest before it is dependent on the basis and dropped.
BASIS_DROP_RTOL = 1e-7
# The count shift τ: these fractions of the lowest body's highest cantilever eigenvalue given, the
# first at least COUNT_CLEARANCE (relative) from every given eigenvalue; the interior solve at τ must
# meet COUNT_SOLVE_RTOL (relative residual).
COUNT_SHIFT_FRACTIONS = (0.8, 0.75, 0.85, 0.7, 0.9, 0.65)
COUNT_CLEARANCE = 0.01
COUNT_SOLVE_RTOL = 1e-8
# A structural check, not part of any bound: each body's part of M φ from its basis (M_II V y +
# F R_iᵀ y_G) against the assembled M φ, relative; they differ by round-off (~1e-15) unless the
# bases and the assembly disagree.
MPHI_CHECK_RTOL = 1e-10


@dataclass(frozen=True)
class Placement:
    """Body ``model`` placed by x = rotation · ξ + translation (global frame, m), joined to
    the reference node through ``region`` (default: the base face)."""

    model: FEModel
    rotation: np.ndarray  # (3, 3) proper orthogonal
    translation: np.ndarray  # (3,) m
    region: object = BaseRegion()

    def __post_init__(self):
        r = np.asarray(self.rotation, dtype=float)
        t = np.asarray(self.translation, dtype=float)
        ok = r.shape == (3, 3) and np.all(np.isfinite(r))
        require(ok and np.abs(r.T @ r - np.eye(3)).max() <= ROTATION_TOL and np.linalg.det(r) > 0.0,
                "rotation", r.tolist() if ok else r.shape, "a proper orthogonal 3 × 3 array (RᵀR = 1, det R = +1)")
        require(t.shape == (3,) and np.all(np.isfinite(t)), "translation", t.tolist(), "3 finite numbers (m)")
        object.__setattr__(self, "rotation", r)
        object.__setattr__(self, "translation", t)

    def to_global(self, points: np.ndarray) -> np.ndarray:
        """Body-frame points (n, 3) → global (n, 3), m."""
        return points @ self.rotation.T + self.translation

    def nodal_rotation(self, n_nodes: int) -> sp.csr_matrix:
        """Block-diagonal turn of ``n_nodes`` node-major nodal vectors, body → global
        components (R on translations and, for 6-DOF nodes, on rotations)."""
        block = sp.block_diag([self.rotation] * (self.model.dofs_per_node // 3))
        return sp.kron(sp.identity(n_nodes, format="csr"), block, format="csr")

    @property
    def reference_turn(self) -> np.ndarray:
        """The 6 × 6 turn of the reference DOF (tx, ty, tz, rx, ry, rz), body → global: R on
        translations and on rotations."""
        return np.kron(np.eye(2), self.rotation)

    def interior_turn(self, n_nodes: int) -> sp.csr_matrix | None:
        """:meth:`nodal_rotation`, or None where the body frame is parallel to the global one
        (R = I exactly: nothing turns, and the sparse products are skipped)."""
        return None if np.array_equal(self.rotation, np.eye(3)) else self.nodal_rotation(n_nodes)


@dataclass(frozen=True)
class AssembledModel:
    """K (N/m, N, N·m) and M (kg, kg·m, kg·m²) of the placed bodies joined at the reference
    node (module docstring for the DOF order); ``parts``: each body's Partition about the
    reference point (body components); ``offsets``: start of each body's block, the last
    entry the first reference DOF."""

    placements: tuple
    reference_point: np.ndarray
    parts: tuple
    offsets: tuple
    K: sp.csr_matrix
    M: sp.csr_matrix

    @property
    def n_dof(self) -> int:
        return self.K.shape[0]

    @property
    def reference_dofs(self) -> slice:
        return slice(self.offsets[-1], self.offsets[-1] + N_RIGID)

    def body_dofs(self, i: int) -> slice:
        return slice(self.offsets[i], self.offsets[i + 1])

    def interior_points(self, i: int) -> np.ndarray:
        """Global positions (m) of body ``i``'s interior nodes, in their DOF order."""
        pl, p = self.placements[i], self.parts[i]
        nodes = p.interior[::pl.model.dofs_per_node] // pl.model.dofs_per_node
        return pl.to_global(pl.model.mesh.points[nodes])

    def rigid_modes(self) -> np.ndarray:
        """(n_dof, 6): the six unit rigid motions about the reference point (global)."""
        g = np.zeros((self.n_dof, N_RIGID))
        for i, pl in enumerate(self.placements):
            g[self.body_dofs(i)] = rigid_body_field(self.interior_points(i), pl.model.dofs_per_node,
                                                    self.reference_point)
        g[self.reference_dofs] = np.eye(N_RIGID)
        return g

    def rigid_mass(self) -> np.ndarray:
        """The 6 × 6 rigid mass of the whole assembly about the reference point (global):
        Gᵀ M G with G = :meth:`rigid_modes`; kg, kg·m, kg·m²."""
        g = self.rigid_modes()
        m = g.T @ (self.M @ g)
        return 0.5 * (m + m.T)

    def embed(self, i: int, vectors: np.ndarray) -> np.ndarray:
        """Body ``i``'s interior vectors (n_I × k, body components, e.g. its cantilever Φ_E)
        as assembled vectors (n_dof × k, global components, zero elsewhere)."""
        p, pl = self.parts[i], self.placements[i]
        require(vectors.shape[0] == p.interior.size, f"vectors of body {i} (rows)", vectors.shape[0],
                f"{p.interior.size} (the body's interior DOF)")
        out = np.zeros((self.n_dof, vectors.shape[1]))
        out[self.body_dofs(i)] = pl.nodal_rotation(p.interior.size // pl.model.dofs_per_node) @ vectors
        return out

    def body_field(self, i: int, vectors: np.ndarray) -> np.ndarray:
        """Assembled vectors (n_dof × k, global components) as body ``i``'s nodal field
        (k, n_nodes, dofs_per_node), body components, every node of its mesh: the interior DOF
        turned back, the attachment region's nodes by their RBE2 slaving to the reference DOF."""
        p, pl = self.parts[i], self.placements[i]
        require(vectors.ndim == 2 and vectors.shape[0] == self.n_dof, "vectors (shape)", vectors.shape,
                f"({self.n_dof}, k)")
        dpn = pl.model.dofs_per_node
        out = np.zeros((pl.model.n_dof, vectors.shape[1]))
        out[p.interior] = pl.nodal_rotation(p.interior.size // dpn).T @ vectors[self.body_dofs(i)]
        turn6 = pl.reference_turn
        out[p.region_dofs] = p.G_region @ (turn6.T @ vectors[self.reference_dofs])
        return out.T.reshape(vectors.shape[1], -1, dpn)


def assemble_bodies(placements, reference_point=(0.0, 0.0, 0.0),
                    interiors: "InteriorFactors | None" = None) -> AssembledModel:
    """Join the placed bodies' attachment regions to one free 6-DOF node at
    ``reference_point`` (global, m) by exact RBE2 elimination; see the module docstring.
    ``interiors``: each body's Partition taken from (or added to) this cache, for placements
    that put the reference point at the same place in the body (e.g. every gimbal angle)."""
    placements = tuple(placements)
    require(len(placements) >= 1 and all(isinstance(p, Placement) for p in placements), "placements",
            len(placements), "one or more fem.assembled.Placement")
    point = np.asarray(reference_point, dtype=float)
    require(point.shape == (3,) and np.all(np.isfinite(point)), "reference_point", point.tolist(),
            "3 finite numbers (m)")
    parts, blocks = [], []
    for pl in placements:
        at = pl.rotation.T @ (point - pl.translation)
        part = partition(pl.model, pl.region, at) if interiors is None else interiors.partition(pl.model, pl.region, at)
        turn = pl.interior_turn(part.interior.size // pl.model.dofs_per_node)
        turn6 = pl.reference_turn
        turned = {}
        for name in ("K", "M"):
            ii, ia, aa = (getattr(part, f"{name}_{block}") for block in ("II", "IA", "AA"))
            turned[name] = (ii if turn is None else turn @ ii @ turn.T, sp.csr_matrix(_turned(turn, ia) @ turn6.T),
                            turn6 @ aa @ turn6.T)
        blocks.append(turned)
        parts.append(part)
    offsets = tuple(int(x) for x in np.cumsum([0] + [p.interior.size for p in parts]))

    def joined(name):
        n = len(placements)
        grid = [[None] * (n + 1) for _ in range(n + 1)]
        for i, b in enumerate(blocks):
            ii, ia, _ = b[name]
            grid[i][i], grid[i][n], grid[n][i] = ii, ia, ia.T
        aa = sum(b[name][2] for b in blocks)
        grid[n][n] = sp.csr_matrix(0.5 * (aa + aa.T))
        a = sp.bmat(grid, format="csr")
        return 0.5 * (a + a.T)  # exactly symmetric after the turns' round-off

    return AssembledModel(placements, point, tuple(parts), offsets, joined("K"), joined("M"))


def _same_interior(a: FEModel, b: FEModel) -> bool:
    """True when ``a`` and ``b`` have equal K_II and M_II on a region: the same model, or models
    differing only in name (same mesh, material and density). A density change alone does not
    qualify under a shift (module docstring)."""
    return a is b or (differs_only_in_density(a, b) and a.body.density == b.body.density)


class InteriorFactors:
    """The placement-independent part of :func:`free_free_modes`: each body's shifted interior
    A_II = K_II − σ M_II (body frame, its attachment region eliminated; DOF order of its
    ``Partition.interior``, node-major (tx, ty, tz[, rx, ry, rz])) factored on first use and
    reused for every later placement of that body, region, shift and method (module docstring).

    Also the bodies' Partitions (:meth:`partition`), which depend on the reference point's
    place in the body, not on the placement.

    And each body's interior Ritz basis for :func:`free_free_ritz_modes` (:meth:`ritz_basis`).

    Attributes: ``n_factorizations`` (how many interior factorizations ran), ``factor_s``
    (their wall time in all, s) and ``basis_s`` (the wall time of the Ritz bases' Krylov
    blocks, s)."""

    def __init__(self):
        self._entries = []  # (model, region, σ, method, Factor)
        self._parts = []  # (model, region, point, Partition)
        self._bases = []  # (CantileverModes, σ, method, InteriorBasis)
        self._counts = []  # (CantileverModes, τ, point, (D(τ), N(τ)))
        self._orderings = []  # (model, region, superlu-nd fill ordering of its interior's pattern)
        self._couplings = []  # (model, region, σ, method, point, coupling())
        self.n_factorizations = 0
        self.factor_s = 0.0
        self.basis_s = 0.0

    def partition(self, model: FEModel, region, point: np.ndarray) -> Partition:
        """``fem.attachment.partition(model, region, point)`` (point: body frame, m), computed on
        first use and reused for the same model and region and a point within POINT_TOL_M."""
        for m, r, p, part in self._parts:
            if m is model and r == region and np.abs(p - point).max() <= POINT_TOL_M:
                return part
        part = partition(model, region, point)
        self._parts.append((model, region, np.array(point, dtype=float), part))
        return part

    def body_factor(self, model: FEModel, region, part: Partition, sigma: float, method: str = "auto") -> Factor:
        """The factor of one body's shifted interior, factored now or reused from a body with
        equal interior matrices.

        Parameters
        ----------
        model, region : the body and its attachment region (body frame).
        part : ``partition(model, region, point)`` for any point (the interior blocks do not
            depend on it): K_II (N/m, N, N·m) and M_II (kg, kg·m, kg·m²).
        sigma : the shift σ (1/s²).
        method : :func:`fem.solver.factorize` method; ``auto``'s mixed precision is not taken for
            a factor reused for this many solves (:func:`fem.solver.kept_method`).

        Returns
        -------
        fem.solver.Factor of K_II − σ M_II."""
        for m, r, s, meth, f in self._entries:
            if r == region and s == sigma and meth == method and _same_interior(m, model):
                return f
        t0 = time.perf_counter()
        a = (part.K_II - sigma * part.M_II).tocsr()
        # superlu-nd's ordering is ours and one for every interior of a pattern; PARDISO orders its node blocks itself
        resolved = kept_method(method)
        ordering = self._nd_ordering(model, region, a) if resolved == "superlu-nd" else None
        f = factorize(a, resolved, model.dofs_per_node, ordering=ordering)
        self.factor_s += time.perf_counter() - t0
        self.n_factorizations += 1
        self._entries.append((model, region, sigma, method, f))
        return f

    def coupling(self, placed: Placement, part: Partition, at: np.ndarray, sigma: float, method: str) -> tuple:
        """(interior Factor, A_IA, W, A_II⁻¹ A_IA) of one body about the reference point ``at``
        (body frame, m; A = K − σM, body components; W = L⁻¹ P A_IA on a Cholesky factor, else
        A_II⁻¹ A_IA), solved once and reused for every placement that puts the point there."""
        for m, r, sg, meth, p, value in self._couplings:
            if m is placed.model and r == placed.region and sg == sigma and meth == method \
                    and np.abs(p - at).max() <= POINT_TOL_M:
                return value
        f = self.body_factor(placed.model, placed.region, part, sigma, method)
        a_ia = np.asarray(part.K_IA - sigma * part.M_IA)
        w = f.forward(a_ia) if f.forward is not None else f.solve(a_ia)
        value = (f, a_ia, w, f.backward(w) if f.forward is not None else w)
        self._couplings.append((placed.model, placed.region, sigma, method, np.array(at, dtype=float), value))
        return value

    def ritz_basis(self, placed: Placement, part: Partition, at: np.ndarray, modes, sigma: float, method: str,
                   n_blocks: int) -> "InteriorBasis":
        """Body ``placed.model``'s interior basis (module docstring) with at least ``n_blocks``
        Krylov blocks, built on first use, extended when more blocks are asked for, and reused
        for every placement of that body (its span does not depend on the reference point).

        Parameters
        ----------
        placed, part : the body's Placement and its Partition about the reference point.
        at : the reference point in the body frame (m).
        modes : fem.modes.CantileverModes of this model and region (Φ_E on ``part.interior``);
            equal modes (the same model, region and eigenvalues) share one basis.
        sigma, method : the shift (1/s²) and factorization method of :meth:`body_factor`.
        n_blocks : Krylov blocks wanted."""
        entry = next((b for m, sg, meth, b in self._bases if _same_modes(m, modes) and sg == sigma and meth == method),
                     None)
        if entry is None:
            entry = InteriorBasis(modes.phi_E, part.M_II @ modes.phi_E, _inertia_load(placed.model, part, at), at)
            self._bases.append((modes, sigma, method, entry))
        if entry.n_blocks < n_blocks and not entry.exhausted:
            factor = self.body_factor(placed.model, placed.region, part, sigma, method)
            t0 = time.perf_counter()
            entry.extend(factor, part.K_II, part.M_II, n_blocks - entry.n_blocks)
            self.basis_s += time.perf_counter() - t0
        return entry

    def dynamic_stiffness(self, placed: Placement, part: Partition, at: np.ndarray, modes, tau: float) -> tuple:
        """(D(τ), N(τ)) of one body, reused for every placement that puts the reference point at
        ``at`` (body frame, m): D(τ) = A_AA − A_IAᵀ A_II⁻¹ A_IA with A = K − τ M (6 × 6, body
        components about that point; K_II − τ M_II indefinite, LU by ``superlu-nd``), the body's
        share of the Schur complement onto the reference DOF at τ; N(τ) the number of its
        cantilever eigenvalues (``modes``) below τ, the negative eigenvalues of its K_II − τ M_II.
        D is None where that solve's relative residual exceeds COUNT_SOLVE_RTOL (τ too near an
        eigenvalue of the interior)."""
        for m, t, p, value in self._counts:
            if t == tau and _same_modes(m, modes) and m.model is placed.model and np.abs(p - at).max() <= POINT_TOL_M:
                return value
        t0 = time.perf_counter()
        a_ii = (part.K_II - tau * part.M_II).tocsr()
        a_ia = np.asarray(part.K_IA - tau * part.M_IA)
        x = factorize(a_ii, ordering=self._nd_ordering(placed.model, placed.region, a_ii)).solve(a_ia)
        exact = np.linalg.norm(a_ii @ x - a_ia) <= COUNT_SOLVE_RTOL * np.linalg.norm(a_ia)
        d = part.K_AA - tau * part.M_AA - a_ia.T @ x
        value = (0.5 * (d + d.T) if exact else None, int(np.sum(modes.omega2 < tau)))
        self._counts.append((modes, tau, np.array(at, dtype=float), value))
        self.factor_s += time.perf_counter() - t0
        self.n_factorizations += 1
        return value

    def _nd_ordering(self, model: FEModel, region, a: sp.csr_matrix) -> tuple:
        """``superlu-nd``'s fill ordering of a body's interior matrix ``a``, computed once for all
        the interiors of one pattern: the same mesh and region (both bodies, both shifts)."""
        for m, r, o in self._orderings:
            if r == region and m.dofs_per_node == model.dofs_per_node and np.array_equal(m.mesh.cells, model.mesh.cells):
                return o
        o = fill_ordering(a, "superlu-nd", model.dofs_per_node)
        self._orderings.append((model, region, o))
        return o


def _same_modes(a, b) -> bool:
    """Cantilever modes ``a`` and ``b`` are the same (one solve, or copies of its leading modes)."""
    return a is b or (a.model is b.model and a.region == b.region and np.array_equal(a.omega2, b.omega2))


def _inertia_load(model: FEModel, part: Partition, at: np.ndarray) -> np.ndarray:
    """F = M_II G_I + M_IA (n_I × 6, body components): the interior's inertia load when the
    reference node at ``at`` (body frame, m) accelerates rigidly (module docstring)."""
    dpn = model.dofs_per_node
    g_i = rigid_body_field(model.mesh.points[part.interior[::dpn] // dpn], dpn, at)
    return part.M_II @ g_i + part.M_IA


class InteriorBasis:
    """One body's interior Ritz basis (module docstring), body frame, ``Partition.interior``
    order: ``vectors`` V (n_I × k, M_II-orthonormal) = its cantilever modes Φ_E, then the Krylov
    blocks of A_II⁻¹ M_II from A_II⁻¹ F, each deflated of all before it; ``stiffness`` Vᵀ K_II V
    and ``mass`` Vᵀ M_II V (≈ I); ``images`` A_II⁻¹ M_II V and ``load_image`` A_II⁻¹ F, with F
    (``inertia_load``) about ``point`` (body frame, m): each placement's residuals then need no
    interior solve; ``exhausted``: the last block added nothing (V is invariant: exact)."""

    def __init__(self, phi_e: np.ndarray, m_phi_e: np.ndarray, inertia_load: np.ndarray, point: np.ndarray):
        self.vectors, self.m_vectors = phi_e, m_phi_e  # V and M_II V
        self.inertia_load, self.point = inertia_load, np.array(point, dtype=float)
        self._load = inertia_load  # the right-hand side of the next block: F, then M_II times the last block
        self._next = None  # A_II⁻¹ (self._load) where already solved: the last block's image
        self.n_blocks = 0
        self.exhausted = False
        self.stiffness = self.mass = self.images = self.load_image = None

    def extend(self, factor: Factor, k_ii: sp.spmatrix, m_ii: sp.spmatrix, n_blocks: int) -> None:
        """Append ``n_blocks`` Krylov blocks: w = A_II⁻¹ (load), M_II-orthogonalized twice against
        the basis (classical Gram–Schmidt on the stored M_II V), then M_II-orthonormalized by its
        Gram matrix's eigenvectors, dropping directions below BASIS_DROP_RTOL of the largest;
        each block's image A_II⁻¹ M_II q is the next block's w; then the reduced matrices of the
        whole basis."""
        v, mv = self.vectors, self.m_vectors
        images = [factor.solve(mv) if self.images is None else self.images]
        for _ in range(n_blocks):
            w = factor.solve(self._load) if self._next is None else self._next
            if self.load_image is None:
                self.load_image = w
            size = np.einsum("ij,ij->j", w, m_ii @ w).max()  # the block's M_II-norm² before the deflation
            for _ in range(2):
                w = w - v @ (mv.T @ w)
            mw = m_ii @ w
            gram = w.T @ mw
            gram, turn = np.linalg.eigh(0.5 * (gram + gram.T))
            keep = gram > (BASIS_DROP_RTOL ** 2) * size
            if not keep.any():  # the basis is invariant under A_II⁻¹ M_II: exact, nothing to add
                self.exhausted = True
                break
            scale = turn[:, keep] / np.sqrt(gram[keep])
            q, mq = w @ scale, mw @ scale
            v, mv = np.hstack([v, q]), np.hstack([mv, mq])
            self._load, self._next = mq, factor.solve(mq)
            images.append(self._next)
            self.n_blocks += 1
        self.vectors, self.m_vectors, self.images = v, mv, np.hstack(images)
        kv = v.T @ (k_ii @ v)
        self.stiffness, self.mass = 0.5 * (kv + kv.T), 0.5 * (v.T @ mv + mv.T @ v)


def _elimination(assembled: AssembledModel, sigma: float, interiors: InteriorFactors, method: str) -> tuple:
    """(bodies, L_S) of the block elimination of K − σM onto the reference DOF (module docstring):
    per body (its DOF slice, nodal turn or None, its transpose, the 6 × 6 turn R_i of the
    reference DOF, its interior Factor, A_IA, W, A_II⁻¹ A_IA) with W = L⁻¹ P A_IA on a Cholesky
    interior (A_II⁻¹ A_IA on an LU one), and the Cholesky factor L_S of the Schur complement
    S = Σ R_i (A_AA − A_IAᵀ A_II⁻¹ A_IA) R_iᵀ; the interior solves from ``interiors``."""
    bodies, schur = [], np.zeros((N_RIGID, N_RIGID))
    for i, (pl, part) in enumerate(zip(assembled.placements, assembled.parts)):
        f, a_ia, w, full = interiors.coupling(pl, part, _body_point(assembled, i), sigma, method)
        coupled = w.T @ w if f.forward is not None else a_ia.T @ w
        r6 = pl.reference_turn
        schur += r6 @ (part.K_AA - sigma * part.M_AA - coupled) @ r6.T
        turn = pl.interior_turn(part.interior.size // pl.model.dofs_per_node)
        turn_t = None if turn is None else turn.T.tocsr()
        bodies.append((assembled.body_dofs(i), turn, turn_t, r6, f, a_ia, w, full))
    return bodies, np.linalg.cholesky(0.5 * (schur + schur.T))


def _reference_solve(bodies, l_s: np.ndarray, inner, b_ref: np.ndarray) -> tuple:
    """A x = b by the block elimination of :func:`_elimination` from the interiors' solves
    ``inner`` (u_i = A_II,i⁻¹ of body i's part of b in body components) and b's reference rows:
    (x's reference rows, [x's rows of each body, global components])."""
    rhs = b_ref.copy()
    for body, u in zip(bodies, inner):
        rhs -= body[3] @ (body[5].T @ u)
    x_ref = sla.cho_solve((l_s, True), rhs)
    return x_ref, [_turned(body[1], u - body[7] @ (body[3].T @ x_ref)) for body, u in zip(bodies, inner)]


def _eliminated_factor(assembled: AssembledModel, sigma: float, interiors: InteriorFactors, method: str) -> Factor:
    """The Factor of ``assembled``'s K − σM by elimination of every body interior onto the six
    reference DOF (module docstring), the interiors' factors from ``interiors``. Its half
    solves exist where the bodies' factors are Cholesky factors."""
    n, ref = assembled.n_dof, assembled.reference_dofs
    bodies, l_s = _elimination(assembled, sigma, interiors, method)
    cholesky = all(b[4].forward is not None for b in bodies)

    def columns(b):
        return np.asarray(b, dtype=float).reshape(n, -1)

    def forward(b):  # F⁻¹ b
        b2 = columns(b)
        y, rhs = np.empty_like(b2), b2[ref].copy()
        for sl, _, turn_t, r6, f, _, w, _ in bodies:
            y[sl] = f.forward(_turned(turn_t, b2[sl]))
            rhs -= r6 @ (w.T @ y[sl])
        y[ref] = sla.solve_triangular(l_s, rhs, lower=True)
        return y.reshape(np.shape(b))

    def backward(y):  # F⁻ᵀ y
        y2 = columns(y)
        x = np.empty_like(y2)
        x[ref] = sla.solve_triangular(l_s, y2[ref], lower=True, trans="T")
        for sl, turn, _, r6, f, _, w, _ in bodies:
            x[sl] = _turned(turn, f.backward(y2[sl] - w @ (r6.T @ x[ref])))
        return x.reshape(np.shape(y))

    def solve(b):  # A⁻¹ b by block elimination (LU interiors)
        b2 = columns(b)
        x = np.empty_like(b2)
        x[ref], parts = _reference_solve(bodies, l_s, [f.solve(_turned(turn_t, b2[sl]))
                                                       for sl, _, turn_t, _, f, _, _, _ in bodies], b2[ref])
        for body, x_i in zip(bodies, parts):
            x[body[0]] = x_i
        return x.reshape(np.shape(b))

    name = f"{bodies[0][4].method} per body"
    if cholesky:
        return Factor(name, lambda b: backward(forward(b)), forward, backward)
    return Factor(name, solve)


def _turned(turn, x):
    """``turn @ x``, or ``x`` where the turn is the identity (None)."""
    return x if turn is None else turn @ x


@dataclass(frozen=True)
class FreeFreeModes:
    """The lowest roots of the assembled model, rigid ones included: ``eigenvalues`` λ = ω²
    (1/s², ascending; the rigid ones ≈ 0 and of either sign by round-off), ``modes``
    (n_dof × k) M-orthonormal, global components; ``factor_method`` how they were found;
    ``eigenvalue_bound`` (1/s², per root, or None: the Lanczos solve's tolerance): a root of the
    model lies within it of each λ (:func:`free_free_ritz_modes`)."""

    assembled: AssembledModel
    eigenvalues: np.ndarray
    modes: np.ndarray
    shift: float  # σ (1/s²)
    factor_method: str
    eigenvalue_bound: np.ndarray | None = None

    @property
    def elastic_bound_rel(self) -> float:
        """The largest certified relative distance of an elastic root from a root of the model
        (bound / λ; 0.0 without a bound)."""
        if self.eigenvalue_bound is None:
            return 0.0
        return float(np.max(self.eigenvalue_bound[N_RIGID:] / self.eigenvalues[N_RIGID:], initial=0.0))

    @property
    def frequencies_hz(self) -> np.ndarray:
        """sign(λ)·√|λ| / 2π (Hz): a rigid root's round-off shows as a tiny ± value."""
        return np.sign(self.eigenvalues) * np.sqrt(np.abs(self.eigenvalues)) / (2.0 * np.pi)

    @property
    def rigid_frequencies_hz(self) -> np.ndarray:
        return self.frequencies_hz[:N_RIGID]

    @property
    def elastic_frequencies_hz(self) -> np.ndarray:
        return self.frequencies_hz[N_RIGID:]

    @property
    def elastic_modes(self) -> np.ndarray:
        return self.modes[:, N_RIGID:]

    def checks(self) -> dict:
        """{name: {value, limit, passed}}: the six rigid roots below RIGID_ROOT_TOL_HZ and the
        first elastic root above it."""
        rigid = float(np.abs(self.rigid_frequencies_hz).max())
        first = float(self.elastic_frequencies_hz[0]) if self.elastic_frequencies_hz.size else math.inf
        out = {"rigid_roots_max_abs_hz": check_record(rigid, RIGID_ROOT_TOL_HZ),
               "first_elastic_root_hz": {"value": first, "limit": RIGID_ROOT_TOL_HZ,
                                         "passed": first > RIGID_ROOT_TOL_HZ}}
        if self.eigenvalue_bound is not None:
            out["elastic_root_bound_max_rel"] = check_record(self.elastic_bound_rel, RITZ_RTOL)
        return out


def free_free_modes(assembled: AssembledModel, n_elastic: int, shift_hz: float = SHIFT_HZ,
                    dense: bool = False, factor_method: str = "auto",
                    interiors: InteriorFactors | None = None) -> FreeFreeModes:
    """The 6 rigid and the lowest ``n_elastic`` elastic roots of ``assembled`` (a degenerate
    group cut by n_elastic is returned whole), by the shifted factorization of the module
    docstring.

    Parameters
    ----------
    assembled : the placed bodies (:func:`assemble_bodies`).
    n_elastic : elastic roots wanted (beyond the six rigid ones).
    shift_hz : f_σ > 0 (Hz), σ = −(2π f_σ)².
    dense : LAPACK on the full matrices (small models; allows every root).
    factor_method : :func:`fem.solver.factorize` method of K − σM, or of each body's interior.
    interiors : solve through the reference node, each body's interior factor taken from (or
        added to) this cache (module docstring); None factorizes the whole K − σM.

    Returns
    -------
    FreeFreeModes: λ (1/s²) ascending with the six rigid roots first; modes M-orthonormal,
    assembled DOF order, global components."""
    sigma = _shift(assembled, n_elastic, shift_hz, dense)
    shifted = (assembled.K - sigma * assembled.M).tocsr()
    dpn = math.gcd(*(pl.model.dofs_per_node for pl in assembled.placements), N_RIGID)
    if dense:
        factor = None
    elif interiors is not None:
        factor = _eliminated_factor(assembled, sigma, interiors, factor_method)
    else:
        factor = factorize(shifted, factor_method, dpn)
    lam, phi = lowest_modes(shifted, assembled.M, N_RIGID + n_elastic, factor=factor, dense=dense,
                            group_rtol=(1.0 + PAIR_RTOL) ** 2 - 1.0)
    return FreeFreeModes(assembled, lam + sigma, phi, sigma, "lapack" if dense else factor.method)


def _shift(assembled: AssembledModel, n_elastic, shift_hz, dense: bool) -> float:
    """σ = −(2π f_σ)² (1/s²) after checking ``n_elastic`` and ``shift_hz`` (free_free_modes)."""
    n_max = assembled.n_dof - N_RIGID - (0 if dense else 1)
    require(isinstance(n_elastic, (int, np.integer)) and not isinstance(n_elastic, bool) and 1 <= n_elastic <= n_max,
            "n_elastic", n_elastic, f"an integer 1 <= n_elastic <= {n_max}")
    require(isinstance(shift_hz, (int, float)) and math.isfinite(shift_hz) and shift_hz > 0.0,
            "shift_hz", shift_hz, "a finite number > 0 (Hz)")
    return -(2.0 * np.pi * shift_hz) ** 2


def free_free_ritz_modes(assembled: AssembledModel, n_elastic: int, interiors: InteriorFactors, body_modes,
                         shift_hz: float = SHIFT_HZ, factor_method: str = "auto") -> FreeFreeModes:
    """The roots of :func:`free_free_modes` (the 6 rigid and the lowest ``n_elastic`` elastic
    ones, a degenerate group whole) by Rayleigh–Ritz on the bodies' interior bases, each root
    certified by its residual and their count by Sylvester's law at τ (module docstring). The
    bases' Krylov blocks are added to until every elastic root's bound is within RITZ_RTOL
    (relative, on λ); where KRYLOV_MAX_BLOCKS do not reach it, the count differs, a wanted root
    lies above τ, or the reference node has no mass of its own (an elastic patch), the placement
    is solved by :func:`free_free_modes`.

    Parameters
    ----------
    assembled : the placed bodies (:func:`assemble_bodies` with ``interiors``).
    n_elastic : elastic roots wanted.
    interiors : the bodies' interior factors and bases, reused across placements.
    body_modes : per placement, fem.modes.CantileverModes of its model on its region, the lowest
        ones of a solve (a component-mode synthesis of these bodies uses them; the more, the
        higher τ can lie), Φ_E in the order of the body's ``Partition.interior``.
    shift_hz, factor_method : as for :func:`free_free_modes`.

    Returns
    -------
    FreeFreeModes with ``eigenvalue_bound`` (1/s²), or free_free_modes' result (its
    ``factor_method`` then says why)."""
    sigma = _shift(assembled, n_elastic, shift_hz, False)
    body_modes = tuple(body_modes)
    require(len(body_modes) == len(assembled.placements), "body_modes", len(body_modes),
            f"one CantileverModes per placement ({len(assembled.placements)})")
    for i, (pl, part, modes) in enumerate(zip(assembled.placements, assembled.parts, body_modes)):
        require(_same_interior(modes.model, pl.model) and modes.region == pl.region
                and modes.phi_E.shape[0] == part.interior.size, f"body_modes[{i}]", modes.model.family,
                "the cantilever modes of that placement's model on its region")

    def lanczos(why: str) -> FreeFreeModes:
        full = free_free_modes(assembled, n_elastic, shift_hz, factor_method=factor_method, interiors=interiors)
        return replace(full, factor_method=f"{full.factor_method} (Lanczos: {why})")

    if any(not np.any(part.M_AA) for part in assembled.parts):
        return lanczos("a massless reference node, whose rigid motions the interior bases would absorb")
    tau = _count_shift(body_modes)
    if tau is None:
        return lanczos("no count shift clear of the cantilever eigenvalues")
    counts = [interiors.dynamic_stiffness(pl, part, _body_point(assembled, i), modes, tau)
              for i, (pl, part, modes) in enumerate(zip(assembled.placements, assembled.parts, body_modes))]
    if any(d is None for d, _ in counts):
        return lanczos("the count's interior solve at τ is not accurate")
    turns = [pl.reference_turn for pl in assembled.placements]
    schur = sum(r @ d @ r.T for r, (d, _) in zip(turns, counts))
    below_tau = sum(n for _, n in counts) + int(np.sum(np.linalg.eigvalsh(0.5 * (schur + schur.T)) < 0.0))
    n_wanted = N_RIGID + n_elastic
    group_rtol = (1.0 + PAIR_RTOL) ** 2 - 1.0
    for pl, part in zip(assembled.placements, assembled.parts):  # the factorizations with all their threads
        interiors.body_factor(pl.model, pl.region, part, sigma, factor_method)
    with threadpool_limits(limits=1, user_api="blas"):  # its six-column solves
        elimination = _elimination(assembled, sigma, interiors, factor_method)
    n_blocks, built = KRYLOV_BLOCKS, None
    while True:
        with threadpool_limits(limits=1, user_api="blas"):  # block solves and small dense products
            bases = [interiors.ritz_basis(pl, part, _body_point(assembled, i), modes, sigma, factor_method, n_blocks)
                     for i, (pl, part, modes) in enumerate(zip(assembled.placements, assembled.parts, body_modes))]
            sizes = [b.vectors.shape[1] for b in bases]
            if sizes == built:
                return lanczos(f"the bases stopped growing at {max(b.n_blocks for b in bases)} blocks")
            built = sizes
            try:
                theta, phi, bound, certified_below_tau = _certified_ritz_pairs(assembled, bases, sigma, n_wanted,
                                                                               group_rtol, tau, elimination)
            except np.linalg.LinAlgError:
                return lanczos("the reduced mass is not positive definite")
            except _Uncertified as e:
                return lanczos(str(e))
        if theta[-1] + bound[-1] >= tau:
            return lanczos("a wanted root above the count shift τ (the cantilever modes given do not reach it)")
        if certified_below_tau == below_tau and np.all(bound[N_RIGID:] <= RITZ_RTOL * theta[N_RIGID:]):
            return FreeFreeModes(assembled, theta, phi, sigma, f"Ritz on {max(b.n_blocks for b in bases)}-block "
                                 f"interior bases, {elimination[0][0][4].method} per body", bound)
        if n_blocks >= KRYLOV_MAX_BLOCKS:
            why = ("its roots below τ count " f"{certified_below_tau} of {below_tau}"
                   if certified_below_tau != below_tau else f"a root not certified by {n_blocks} blocks")
            return lanczos(why)
        n_blocks = min(n_blocks + KRYLOV_MORE, KRYLOV_MAX_BLOCKS)


def _body_point(assembled: AssembledModel, i: int) -> np.ndarray:
    """The reference point in body ``i``'s frame (m)."""
    pl = assembled.placements[i]
    return pl.rotation.T @ (assembled.reference_point - pl.translation)


def _count_shift(body_modes) -> float | None:
    """τ (1/s²) of the root count: COUNT_SHIFT_FRACTIONS of the lowest body's highest cantilever
    eigenvalue given, the first at least COUNT_CLEARANCE (relative) from every eigenvalue given;
    None if none is."""
    top = min(float(m.omega2.max()) for m in body_modes)
    given = np.concatenate([m.omega2 for m in body_modes])
    return next((c * top for c in COUNT_SHIFT_FRACTIONS
                 if np.min(np.abs(given - c * top)) > COUNT_CLEARANCE * c * top), None)


class _Uncertified(Exception):
    """The Ritz solve cannot certify this placement (its message says why); Lanczos solves it."""


def _certified_ritz_pairs(assembled: AssembledModel, bases, sigma: float, n_wanted: int, group_rtol: float,
                          tau: float, elimination: tuple) -> tuple:
    """(θ ascending, φ M-orthonormal, bound on |λ − θ| per pair (1/s²), the number of certified
    intervals wholly below ``tau``): the n_wanted lowest Ritz pairs of (K, M) on Ψ = [each
    body's basis embedded, G] and the partners of a group they would cut, with the residual
    bounds of the module docstring (A⁻¹ by the block elimination ``elimination`` of
    :func:`_elimination`); the pairs below τ beyond them are certified too, for the count.
    Raises _Uncertified where Ψ holds fewer pairs than that.

    Ψᵀ K Ψ and Ψᵀ M Ψ come from the bases' own reduced matrices: a body's columns are zero on
    the other bodies and the reference DOF, K G = 0, and the turns are orthogonal, so Ψᵀ K Ψ =
    diag(V_iᵀ K_II V_i, 0) and Ψᵀ M Ψ has blocks V_iᵀ M_II V_i, V_iᵀ F_i R_iᵀ (R_i the turn of
    the six reference DOF) and Gᵀ M G — Eq 24's pattern on a larger basis. Likewise body i's
    part of M φ is T_i (M_II V_i y_i + F_i R_iᵀ y_G) (φ = Ψ y, T_i its nodal turn), so its
    interior solve is the bases' images times y, no solve; that part is checked against the
    assembled M φ, whose reference rows the elimination takes."""
    bodies, l_s = elimination
    sizes = [b.vectors.shape[1] for b in bases]
    edges = np.cumsum([0] + sizes)
    n_b = edges[-1]
    loads = []  # per body (F about the reference point, A_II⁻¹ F)
    for i, (b, body, pl, part) in enumerate(zip(bases, bodies, assembled.placements, assembled.parts)):
        at = _body_point(assembled, i)
        if np.abs(at - b.point).max() <= POINT_TOL_M:
            loads.append((b.inertia_load, b.load_image))
        else:
            load = _inertia_load(pl.model, part, at)
            loads.append((load, body[4].solve(load)))
    k_r, m_r = np.zeros((n_b + N_RIGID,) * 2), np.zeros((n_b + N_RIGID,) * 2)
    for b, body, (load, _), lo, hi in zip(bases, bodies, loads, edges[:-1], edges[1:]):
        k_r[lo:hi, lo:hi], m_r[lo:hi, lo:hi] = b.stiffness, b.mass
        m_r[lo:hi, n_b:] = (b.vectors.T @ load) @ body[3].T
    m_r[n_b:, :n_b] = m_r[:n_b, n_b:].T
    g = assembled.rigid_modes()
    m_g = assembled.M @ g
    m_r[n_b:, n_b:] = 0.5 * (g.T @ m_g + m_g.T @ g)
    theta, y = sla.eigh(k_r, m_r)
    mu_all = 1.0 / (theta - sigma)  # descending
    if n_wanted >= theta.size:
        raise _Uncertified("the interior bases hold fewer pairs than wanted")
    n_keep = _with_partners(mu_all, n_wanted, group_rtol)
    count = max(n_keep, int(np.sum(theta < tau)) + 1)  # and the first one at or above τ
    if count > theta.size:
        raise _Uncertified("the interior bases hold fewer pairs than the count at τ needs")
    theta, y, mu = theta[:count], y[:, :count], mu_all[:count]
    phi = g @ y[n_b:]
    for i, (b, lo, hi) in enumerate(zip(bases, edges[:-1], edges[1:])):
        phi += assembled.embed(i, b.vectors @ y[lo:hi])
    m_phi = assembled.M @ phi
    inner = []
    for b, body, (load, load_image), lo, hi in zip(bases, bodies, loads, edges[:-1], edges[1:]):
        rigid = body[3].T @ y[n_b:]  # the reference node's motion, body components
        part_of_m_phi = _turned(body[2], m_phi[body[0]])
        if np.linalg.norm(part_of_m_phi - b.m_vectors @ y[lo:hi] - load @ rigid) > MPHI_CHECK_RTOL * np.linalg.norm(part_of_m_phi):
            raise _Uncertified("the interior bases' M φ differs from the assembled model's")
        inner.append(b.images @ y[lo:hi] + load_image @ rigid)
    x_ref, parts = _reference_solve(bodies, l_s, inner, m_phi[assembled.reference_dofs])
    s = np.empty_like(phi)
    s[assembled.reference_dofs] = x_ref
    for body, x_i in zip(bodies, parts):
        s[body[0]] = x_i
    # S φ − μ φ from A⁻¹ (M φ): the same as −μ A⁻¹ (K φ − θ M φ) without that residual's
    # round-off of order ε ‖K‖ ‖φ‖, which A⁻¹ does not damp enough (~1e-9 of λ here)
    s -= phi * mu
    m_s = assembled.M @ s
    radius = np.sqrt(np.maximum(np.einsum("ij,ij->j", s, m_s), 0.0))
    # clusters: runs of pairs whose intervals μ ± radius overlap (μ descending); each bounded by
    # its residual block's M-norm, until the clusters' intervals are disjoint
    while True:
        runs = np.split(np.arange(count), np.flatnonzero(mu[1:] + radius[1:] < mu[:-1] - radius[:-1]) + 1)
        grown = radius.copy()
        for run in (r for r in runs if r.size > 1):
            block = s[:, run].T @ m_s[:, run]
            grown[run] = np.sqrt(max(np.linalg.eigvalsh(0.5 * (block + block.T)).max(), 0.0))
        if np.array_equal(grown, radius):
            break
        radius = grown
    with np.errstate(divide="ignore"):
        far = np.where(mu > radius, 1.0 / np.maximum(mu - radius, 0.0) - 1.0 / mu, np.inf)
    near = 1.0 / mu - 1.0 / (mu + radius)
    bound = np.maximum(far, near)
    certified_below = int(np.sum(theta + far < tau))
    return theta[:n_keep], phi[:, :n_keep], bound[:n_keep], certified_below
