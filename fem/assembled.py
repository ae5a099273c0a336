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
to its tolerance. Two bodies share one interior factor only where their shifted interiors are
equal: a receiver that is the transmitter at another density has K_II,r = K_II,t but
M_II,r = s M_II,t, and K − σ s M is no multiple of K − σ M for σ ≠ 0, so it is factored apart.
"""

import math
import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from fem.attachment import BaseRegion, Partition, partition
from fem.checks import check_record
from fem.errors import require
from fem.model import FEModel, rigid_body_field
from fem.scaling import differs_only_in_density
from fem.solver import Factor, factorize, lowest_modes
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
        turn6 = np.kron(np.eye(2), pl.rotation)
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
        turn6 = sp.block_diag([pl.rotation] * 2).toarray()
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

    Attributes: ``n_factorizations`` (how many interior factorizations ran) and ``factor_s``
    (their wall time in all, s)."""

    def __init__(self):
        self._entries = []  # (model, region, σ, method, Factor)
        self._parts = []  # (model, region, point, Partition)
        self.n_factorizations = 0
        self.factor_s = 0.0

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
        method : :func:`fem.solver.factorize` method.

        Returns
        -------
        fem.solver.Factor of K_II − σ M_II."""
        for m, r, s, meth, f in self._entries:
            if r == region and s == sigma and meth == method and _same_interior(m, model):
                return f
        t0 = time.perf_counter()
        f = factorize((part.K_II - sigma * part.M_II).tocsr(), method, model.dofs_per_node)
        self.factor_s += time.perf_counter() - t0
        self.n_factorizations += 1
        self._entries.append((model, region, sigma, method, f))
        return f


def _eliminated_factor(assembled: AssembledModel, sigma: float, interiors: InteriorFactors, method: str) -> Factor:
    """The Factor of ``assembled``'s K − σM by elimination of every body interior onto the six
    reference DOF (module docstring), the interiors' factors from ``interiors``. Its half
    solves exist where the bodies' factors are Cholesky factors."""
    n, ref = assembled.n_dof, assembled.reference_dofs
    bodies, schur = [], np.zeros((N_RIGID, N_RIGID))
    for i, (pl, part) in enumerate(zip(assembled.placements, assembled.parts)):
        f = interiors.body_factor(pl.model, pl.region, part, sigma, method)
        a_ia = np.asarray(part.K_IA - sigma * part.M_IA)  # body components, about the reference point
        w = f.forward(a_ia) if f.forward is not None else f.solve(a_ia)  # L⁻¹ P A_IA, or A_II⁻¹ A_IA
        coupled = w.T @ w if f.forward is not None else a_ia.T @ w
        r6 = sp.block_diag([pl.rotation] * 2).toarray()
        schur += r6 @ (part.K_AA - sigma * part.M_AA - coupled) @ r6.T
        turn = pl.interior_turn(part.interior.size // pl.model.dofs_per_node)
        turn_t = None if turn is None else turn.T.tocsr()
        bodies.append((assembled.body_dofs(i), turn, turn_t, r6, f, a_ia, w))
    l_s = np.linalg.cholesky(0.5 * (schur + schur.T))
    cholesky = all(b[4].forward is not None for b in bodies)

    def columns(b):
        return np.asarray(b, dtype=float).reshape(n, -1)

    def forward(b):  # F⁻¹ b
        b2 = columns(b)
        y, rhs = np.empty_like(b2), b2[ref].copy()
        for sl, _, turn_t, r6, f, _, w in bodies:
            y[sl] = f.forward(_turned(turn_t, b2[sl]))
            rhs -= r6 @ (w.T @ y[sl])
        y[ref] = sla.solve_triangular(l_s, rhs, lower=True)
        return y.reshape(np.shape(b))

    def backward(y):  # F⁻ᵀ y
        y2 = columns(y)
        x = np.empty_like(y2)
        x[ref] = sla.solve_triangular(l_s, y2[ref], lower=True, trans="T")
        for sl, turn, _, r6, f, _, w in bodies:
            x[sl] = _turned(turn, f.backward(y2[sl] - w @ (r6.T @ x[ref])))
        return x.reshape(np.shape(y))

    def solve(b):  # A⁻¹ b by block elimination (LU interiors)
        b2 = columns(b)
        x, rhs = np.empty_like(b2), b2[ref].copy()
        inner = [f.solve(_turned(turn_t, b2[sl])) for sl, _, turn_t, _, f, _, _ in bodies]
        for (_, _, _, r6, _, a_ia, _), u in zip(bodies, inner):
            rhs -= r6 @ (a_ia.T @ u)
        x[ref] = sla.cho_solve((l_s, True), rhs)
        for (sl, turn, _, r6, _, _, w), u in zip(bodies, inner):
            x[sl] = _turned(turn, u - w @ (r6.T @ x[ref]))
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
    (n_dof × k) M-orthonormal, global components."""

    assembled: AssembledModel
    eigenvalues: np.ndarray
    modes: np.ndarray
    shift: float  # σ (1/s²)
    factor_method: str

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
        return {"rigid_roots_max_abs_hz": check_record(rigid, RIGID_ROOT_TOL_HZ),
                "first_elastic_root_hz": {"value": first, "limit": RIGID_ROOT_TOL_HZ,
                                          "passed": first > RIGID_ROOT_TOL_HZ}}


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
    n_dof = assembled.n_dof
    require(isinstance(n_elastic, (int, np.integer)) and not isinstance(n_elastic, bool)
            and 1 <= n_elastic <= n_dof - N_RIGID - (0 if dense else 1), "n_elastic", n_elastic,
            f"an integer 1 <= n_elastic <= {n_dof - N_RIGID - (0 if dense else 1)}")
    require(isinstance(shift_hz, (int, float)) and math.isfinite(shift_hz) and shift_hz > 0.0,
            "shift_hz", shift_hz, "a finite number > 0 (Hz)")
    sigma = -(2.0 * np.pi * shift_hz) ** 2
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
