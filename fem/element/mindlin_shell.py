"""Quadratic 9-node degenerated Reissner–Mindlin shell (thick wall, t/R ≈ 0.4).

Formulation: the degenerated-solid shell of Ahmad, Irons & Zienkiewicz, "Analysis of thick and
thin shell structures by curved finite elements", IJNME 2 (1970) 419–451, as presented by
Bathe, *Finite Element Procedures* (2nd ed. 2014) §5.4, and Zienkiewicz & Taylor, *The Finite
Element Method for Solid and Structural Mechanics* (6th ed.), ch. 16. With the Lagrangian shape
functions N_a(ξ, η), the mid-surface nodes x_a, the nodal directors n_a (unit, normal to the
mid-surface) and h = t/2:

    geometry      x(ξ, η, ζ) = Σ_a N_a (x_a + ζ h n_a)
    displacement  u(ξ, η, ζ) = Σ_a N_a (u_a + ζ h θ_a × n_a),   ζ ∈ [−1, 1]

so straight fibres stay straight (Reissner–Mindlin), the through-thickness Jacobian is the true
3-D one (the curved wall's volume, mass and inertia are those of the thick annulus, not of a
flat-lamina approximation) and a rigid motion u = u_0 + ω × x, θ_a = ω is reproduced exactly.
Strains: the linear covariant strains e_kl = ½ (g_k·u,l + g_l·u,k) (MITC9-interpolated, see
Locking) mapped to the lamina frame (e1 ∥ g_1, e3 normal to the ζ = const surface, e2 = e3 × e1)
by ε_ab = Σ e_kl (e_a·g^k)(e_b·g^l); the lamina stress is plane (σ33 = 0):
σ = D ε with ε = (ε11, ε22, γ12, γ13, γ23), D = E/(1−ν²)[[1, ν, 0], [ν, 1, 0], [0, 0, (1−ν)/2]]
in-plane and κ G on the two transverse shears, κ = 5/6 (Reissner's shear correction).
Mass: consistent, ρ ∫ Nᵀ N dV from the same kinematics, so it includes the rotary inertia of the
fibres (ρ t³/12 per unit area for tangential rotations).

Drilling: θ·n does not enter θ × n, so the normal rotation has no stiffness. We add the
Hughes–Brezzi-type drilling energy ½ ∫ k_d (θ·n − ½ n·curl u)² dA on the mid-surface (ζ = 0),
with ½ n·curl u = ½ (e2·∂u/∂s1 − e1·∂u/∂s2) the in-plane rotation of the material; it vanishes
for every rigid motion (u = ω × x, θ = ω gives ½ n·curl u = ω·n), so the six rigid modes stay
free. k_d = α κ G t with α = DRILLING_FACTOR = 1e-3: small enough not to stiffen the physical
modes (bench/shell_study.py, 16 × 8 mesh: the first 10 frequencies move ≤ 3e-6 relative between
α = 1e-4 and 1e-3, 3e-5 at 1e-2, while α = 1 stiffens torsion by 0.24 %), large enough that
no spurious zero-energy mode remains (tests: exactly six on one element and on a free tube).
The drilling DOF gets the rotary mass α ρ t³/12 (θ·n)² per unit area: the kinematics give a
fibre no polar inertia, but M must be positive definite, and with this choice the decoupled
drilling oscillator sits at ω² = k_d / I_d = 12 κ G / (ρ t²), Mindlin's thickness-shear
cut-off (≈ 520 Hz for the transmitter) whatever α, far above the modes of interest. Its share
of the rigid inertia is ≈ α t²/(12 R²) ≈ 1e-5 relative.

Locking: the plain displacement-based 9-node element (full 3 × 3 integration) shows membrane
locking on the inextensional n = 2 ovalling modes of this tube: with 8 × 4 elements it is 8 %
too stiff there, 0.66 % with 16 × 8 (bench/shell_study.py). We therefore use the MITC9
assumed covariant strains of Bucalem & Bathe, "Higher-order MITC general shell elements",
IJNME 36 (1993) 3729–3754: e_rr, e_rt tied at (±1/√3) × (0, ±√(3/5)) and interpolated
linearly in ξ, quadratically in η; e_ss, e_st on the transposed points; e_rs tied at the
2 × 2 Gauss points, bilinear; e_tt does not enter the lamina strains (e_a·g³ = 0 for a = 1, 2).
The tying is done on each ζ layer. MITC9 brings the 8 × 4
ovalling error to 1.3 % and the 16 × 8 one to 0.12 %, with no spurious zero-energy mode.

Integration: 3 × 3 Gauss in (ξ, η); N_THICKNESS = 3 Gauss points in ζ. Through the wall the
mass integrand is a polynomial of degree ≤ 4 in ζ (exact with 3 points); the stiffness
integrand is rational in (1 + ζ h/R) because of the curved metric (h/R = 0.2 here), so 2 points,
exact for a flat plate, are not enough: on the 16 × 8 mesh they are 4.4e-3 off on the ovalling
modes against a 6-point rule, 3 points 4.6e-5, 4 points 5e-7 (bench/shell_study.py).
The drilling term uses the 3 × 3 rule at ζ = 0.

Node order: meshio ``quad9`` (corners 0–3, mid-sides 4 (0–1), 5 (1–2), 6 (2–3), 7 (3–0),
centre 8), natural coordinates :data:`fem.mesh.node_order.QUAD9_NATURAL_COORDS`. DOF order per node, GLOBAL body axes:
(tx, ty, tz, rx, ry, rz), translations m, rotations rad (right-hand rule about t1, t2, t3);
element matrices are node-major (node a's six DOF at rows 6a..6a+5). Directors n_a: the unit
average of the element normals x,ξ × x,η at node a over the elements sharing it (outward for
the mesh of :mod:`fem.mesh.shell`). Units: K in N/m, N, N·m; M in kg, kg·m, kg·m². The
assembled K and M are what :mod:`fem.attachment` partitions for thesis Eq 11–13.
"""

import numpy as np

from fem.body import HollowCylinder
from fem.element.chunks import for_each_chunk
from fem.errors import require
from fem.mesh import Mesh
from fem.mesh.node_order import QUAD9_NATURAL_COORDS
from brm_kernel.rigid_body import skew

DOFS_PER_NODE = 6
NODES_PER_ELEMENT = 9
SHEAR_CORRECTION = 5.0 / 6.0
DRILLING_FACTOR = 1.0e-3
N_THICKNESS = 3
_CHUNK = 128  # elements per batch of the kernel (its einsum work arrays: ~0.5 MB per element)


def _lagrange2(s):
    """Quadratic Lagrange values and derivatives at nodes s = −1, 0, 1: arrays (..., 3)."""
    s = np.asarray(s, float)[..., None]
    val = np.concatenate([0.5 * s * (s - 1.0), 1.0 - s**2, 0.5 * s * (s + 1.0)], axis=-1)
    der = np.concatenate([s - 0.5, -2.0 * s, s + 0.5], axis=-1)
    return val, der


def shape_functions(xi, eta):
    """N (q, 9) and dN/d(ξ, η) (q, 2, 9) of the quad9 element at points (ξ, η) of shape (q,)."""
    ix = (QUAD9_NATURAL_COORDS[:, 0] + 1).astype(int)
    iy = (QUAD9_NATURAL_COORDS[:, 1] + 1).astype(int)
    lx, dlx = _lagrange2(xi)
    ly, dly = _lagrange2(eta)
    n = lx[:, ix] * ly[:, iy]
    dn = np.stack([dlx[:, ix] * ly[:, iy], lx[:, ix] * dly[:, iy]], axis=1)
    return n, dn


def _gauss_3x3():
    g, w = np.polynomial.legendre.leggauss(3)
    xi, eta = np.meshgrid(g, g, indexing="ij")
    return xi.ravel(), eta.ravel(), np.outer(w, w).ravel()


def nodal_directors(mesh: Mesh) -> np.ndarray:
    """Unit directors n_a (n_nodes, 3): element normals x,ξ × x,η at the nodes, averaged."""
    _, dn = shape_functions(QUAD9_NATURAL_COORDS[:, 0], QUAD9_NATURAL_COORDS[:, 1])  # (9 nodes, 2, 9)
    x = mesh.points[mesh.cells]  # (ne, 9, 3)
    t = np.einsum("akb,ebi->eaki", dn, x)
    normal = np.cross(t[:, :, 0], t[:, :, 1])
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    acc = np.zeros_like(mesh.points)
    np.add.at(acc, mesh.cells.ravel(), normal.reshape(-1, 3))
    return acc / np.linalg.norm(acc, axis=-1, keepdims=True)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _layer(x, d, h, n, dn, zeta):
    """Jacobian, displacement and natural-derivative operators of the ζ layer at in-plane
    points with shape functions N (q, 9), dN (q, 2, 9).

    Returns jac (ne, q, 3, 3) with jac[k, j] = ∂x_j/∂ξ_k (rows: covariant base vectors g_k),
    U (ne, q, 3, 54) with u = U d, and D (ne, q, 3, 3, 54) with D[k, i] d = ∂u_i/∂ξ_k."""
    ne, q = x.shape[0], n.shape[0]
    jac = np.empty((ne, q, 3, 3))
    jac[:, :, :2] = np.einsum("qka,eai->eqki", dn, x + zeta * h * d)
    jac[:, :, 2] = h * np.einsum("qa,eai->eqi", n, d)
    # u = Σ_a N_a T_a(ζ) d_a with T_a = [1, −ζ h S(n_a)] (θ × n = −S(n) θ)
    ta = np.zeros((ne, NODES_PER_ELEMENT, 3, 6))
    ta[..., :3] = np.eye(3)
    ta[..., 3:] = -zeta * h * skew(d)
    dta = np.zeros_like(ta)  # ∂T_a/∂ζ
    dta[..., 3:] = -h * skew(d)
    disp = np.einsum("qa,eaij->eqiaj", n, ta).reshape(ne, q, 3, -1)
    grad_nat = np.concatenate([np.einsum("qka,eaij->eqkiaj", dn, ta),
                               np.einsum("qa,eaij->eqiaj", n, dta)[:, :, None]], axis=2)
    return jac, disp, grad_nat.reshape(ne, q, 3, 3, -1)


def _covariant_strain(jac, grad_nat):
    """Covariant strain operator e_kl = ½ (g_k·∂u/∂ξ_l + g_l·∂u/∂ξ_k), (ne, q, 3, 3, 54)."""
    g_du = np.einsum("eqki,eqliD->eqklD", jac, grad_nat)
    return 0.5 * (g_du + g_du.transpose(0, 1, 3, 2, 4))


def _lamina_frame(jac):
    """Rows e1 ∥ g_1, e2, e3 ∥ g_1 × g_2 of the lamina frame, (ne, q, 3, 3)."""
    e3 = _unit(np.cross(jac[:, :, 0], jac[:, :, 1]))
    e1 = _unit(jac[:, :, 0])
    return np.stack([e1, np.cross(e3, e1), e3], axis=2)


def _lagrange(nodes, s):
    """Lagrange basis over ``nodes`` evaluated at points ``s``: (len(s), len(nodes))."""
    nodes, s = np.asarray(nodes, float), np.asarray(s, float)
    out = np.ones((s.size, nodes.size))
    for i, ni in enumerate(nodes):
        for j, nj in enumerate(nodes):
            if i != j:
                out[:, i] *= (s - nj) / (ni - nj)
    return out


def _tying_scheme(xi, eta):
    """MITC9 tying points and their interpolation to (ξ, η) (Bucalem & Bathe 1993).

    Returns {component pairs: (tying ξ, tying η, P)} where P (q, p) interpolates the values at
    the p tying points to the q points (ξ, η): e_rr and e_rt on (±a) × (−b, 0, b), linear in ξ and
    quadratic in η; e_ss and e_st on the transposed set; e_rs on (±a) × (±a), bilinear;
    a = 1/√3, b = √(3/5)."""
    a, b = 1.0 / np.sqrt(3.0), np.sqrt(0.6)
    two, three = np.array([-a, a]), np.array([-b, 0.0, b])

    def tensor(nx, ny):
        tx, ty = (g.ravel() for g in np.meshgrid(nx, ny, indexing="ij"))
        p = np.einsum("qi,qj->qij", _lagrange(nx, xi), _lagrange(ny, eta)).reshape(xi.size, -1)
        return tx, ty, p

    return {((0, 0), (0, 2)): tensor(two, three),
            ((1, 1), (1, 2)): tensor(three, two),
            ((0, 1),): tensor(two, two)}


def _assumed_strain(x, d, h, zeta, xi, eta, jac, grad_nat):
    """MITC9 covariant strains at (ξ, η): e_rr, e_ss, e_rs, e_rt, e_st from the tying points
    (e_tt is left displacement-based; the lamina strains do not use it)."""
    cov = _covariant_strain(jac, grad_nat)
    for pairs, (tx, ty, p) in _tying_scheme(xi, eta).items():
        n_t, dn_t = shape_functions(tx, ty)
        cov_t = _covariant_strain(*_layer(x, d, h, n_t, dn_t, zeta)[::2])
        for k, l in pairs:
            cov[:, :, k, l] = cov[:, :, l, k] = np.einsum("qp,epD->eqD", p, cov_t[:, :, k, l])
    return cov


def lamina_elasticity(body: HollowCylinder) -> np.ndarray:
    """5 × 5 plane-stress lamina matrix for (ε11, ε22, γ12, γ13, γ23), Pa."""
    e, nu, g = body.youngs_modulus, body.poisson_ratio, body.shear_modulus
    c = np.zeros((5, 5))
    c[:2, :2] = e / (1.0 - nu**2) * np.array([[1.0, nu], [nu, 1.0]])
    c[2, 2] = g
    c[3, 3] = c[4, 4] = SHEAR_CORRECTION * g
    return c


def _chunk_matrices(x, d, body: HollowCylinder, n_thickness: int, drilling_factor: float, assumed_strain: bool):
    """(Ke, Me) of the elements with node coordinates ``x`` and directors ``d`` (ne, 9, 3)."""
    t, rho = body.thickness, body.density
    h = 0.5 * t
    xi, eta, w2 = _gauss_3x3()
    n, dn = shape_functions(xi, eta)
    c = lamina_elasticity(body)
    ne, nd = x.shape[0], NODES_PER_ELEMENT * DOFS_PER_NODE
    ke = np.zeros((ne, nd, nd))
    me = np.zeros((ne, nd, nd))
    gz, wz = np.polynomial.legendre.leggauss(n_thickness)
    for zeta, w1 in zip(gz, wz):  # loop over thickness points only; elements and (ξ, η) batched
        jac, disp, grad_nat = _layer(x, d, h, n, dn, zeta)
        cov = (_assumed_strain(x, d, h, zeta, xi, eta, jac, grad_nat) if assumed_strain
               else _covariant_strain(jac, grad_nat))
        # lamina strains ε_ab = Σ_kl (e_a·g^k) e_kl (e_b·g^l), contravariant g^k = column k of J⁻¹
        cf = np.einsum("eqaj,eqjk->eqak", _lamina_frame(jac), np.linalg.inv(jac))
        eps = np.einsum("eqak,eqklD,eqbl->eqabD", cf, cov, cf, optimize=True)
        strain = np.stack([eps[:, :, 0, 0], eps[:, :, 1, 1], 2.0 * eps[:, :, 0, 1],
                           2.0 * eps[:, :, 0, 2], 2.0 * eps[:, :, 1, 2]], axis=2)
        dv = np.linalg.det(jac) * (w1 * w2)
        ke += np.einsum("eq,eqsD,st,eqtF->eDF", dv, strain, c, strain, optimize=True)
        me += rho * np.einsum("eq,eqiD,eqiF->eDF", dv, disp, disp, optimize=True)
    # drilling on the mid-surface: ½ k_d (θ·n − ½ n·curl u)², rotary mass ½ I_d (θ·n)²
    jac, _, grad_nat = _layer(x, d, h, n, dn, 0.0)
    frame = _lamina_frame(jac)
    cf = np.einsum("eqaj,eqjk->eqak", frame, np.linalg.inv(jac))
    e_du = np.einsum("eqai,eqkiD->eqakD", frame, grad_nat)  # e_a · ∂u/∂ξ_k
    half_curl = 0.5 * np.einsum("eqkD,eqk->eqD", e_du[:, :, 1], cf[:, :, 0]) \
        - 0.5 * np.einsum("eqkD,eqk->eqD", e_du[:, :, 0], cf[:, :, 1])  # ½(e2·∂u/∂s1 − e1·∂u/∂s2)
    spin = np.zeros((ne, n.shape[0], NODES_PER_ELEMENT, DOFS_PER_NODE))
    spin[..., 3:] = np.einsum("qa,eqi->eqai", n, frame[:, :, 2])  # θ·n = Σ_a N_a n·θ_a
    spin = spin.reshape(ne, n.shape[0], nd)
    drill = spin - half_curl
    da = np.linalg.norm(np.cross(jac[:, :, 0], jac[:, :, 1]), axis=-1) * w2
    k_d = drilling_factor * SHEAR_CORRECTION * body.shear_modulus * t
    i_d = drilling_factor * rho * t**3 / 12.0
    ke += k_d * np.einsum("eq,eqD,eqF->eDF", da, drill, drill)
    me += i_d * np.einsum("eq,eqD,eqF->eDF", da, spin, spin)
    return ke, me


def element_matrices(mesh: Mesh, body: HollowCylinder, n_thickness: int = N_THICKNESS,
                     drilling_factor: float = DRILLING_FACTOR, assumed_strain: bool = True):
    """Batched (Ke, Me), each (n_elements, 54, 54), node-major DOF (tx, ty, tz, rx, ry, rz) per
    node in global axes; K in N/m…N·m, M in kg…kg·m². ``n_thickness`` Gauss points through the
    wall (≥ 2); ``drilling_factor`` α of k_d = α κ G t (> 0); ``assumed_strain`` False gives the
    plain displacement-based element (kept as the locking reference of the tests and bench)."""
    require(mesh.cell_type == "quad9", "cell_type", mesh.cell_type, "'quad9' (fem.mesh.shell)")
    require(isinstance(n_thickness, (int, np.integer)) and n_thickness >= 2, "n_thickness", n_thickness,
            "an integer >= 2")
    require(isinstance(drilling_factor, (int, float)) and drilling_factor > 0.0, "drilling_factor",
            drilling_factor, "a number > 0")
    x = mesh.points[mesh.cells]
    d = nodal_directors(mesh)[mesh.cells]
    nd = NODES_PER_ELEMENT * DOFS_PER_NODE
    ke = np.empty((mesh.n_elements, nd, nd))
    me = np.empty((mesh.n_elements, nd, nd))

    def kernel(s: slice):
        ke[s], me[s] = _chunk_matrices(x[s], d[s], body, n_thickness, drilling_factor, assumed_strain)

    for_each_chunk(kernel, mesh.n_elements, _CHUNK)
    return ke, me
