"""20-node serendipity hexahedron (3-D isotropic linear elasticity), consistent mass.

Formulation: isoparametric displacement element with the quadratic serendipity shape functions
(Zienkiewicz, Taylor & Zhu, *The Finite Element Method: Its Basis and Fundamentals*, 7th ed.,
§6.6 / Table 6.4; Bathe, *Finite Element Procedures*, 1996, §5.3, Fig. 5.5); stiffness
Ke = ∫ Bᵀ D B dV and consistent mass Me = ρ ∫ Nᵀ N dV. It is the same element as CalculiX's
C3D20 (full integration), against which ``tests/modal_data/test_calculix.py`` checks it.

Node order: meshio "hexahedron20" = VTK quadratic hexahedron = Abaqus/CalculiX C3D20:
corners 0–7 at the natural coordinates (ξ, η, ζ) of ``NATURAL_COORDS``, then the mid-edge
nodes of edges 0-1, 1-2, 2-3, 3-0, 4-5, 5-6, 6-7, 7-4, 0-4, 1-5, 2-6, 3-7.

DOF order: 3 per node (tx, ty, tz), translations in m along the body-frame axes; element DOF
vectors are node-major, index = 3·local_node + component (matches :mod:`fem.assembly`).

Voigt order of strain and stress: (εxx, εyy, εzz, γyz, γzx, γxy) with engineering shear
strains γ = 2ε, stresses (σxx, σyy, σzz, τyz, τzx, τxy).

Integration: full 3 × 3 × 3 Gauss–Legendre (points 0, ±√(3/5); weights 8/9, 5/9) for both K
and M, as C3D20 does. It integrates the mass of an affine element exactly.

Units: SI — coordinates m, E in Pa, ρ in kg/m³; K in N/m, M in kg.
"""

import numpy as np

from fem.errors import require

DOFS_PER_NODE = 3

NATURAL_COORDS = np.array([
    [-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
    [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1],
    [0, -1, -1], [1, 0, -1], [0, 1, -1], [-1, 0, -1],
    [0, -1, 1], [1, 0, 1], [0, 1, 1], [-1, 0, 1],
    [-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0],
], dtype=float)

_CHUNK = 512  # elements per batch: the B array is 78 kB per element (27 × 6 × 60 doubles)


def gauss_3x3x3():
    """The 27 Gauss points (27, 3) and weights (27,) on [−1, 1]³."""
    g = np.sqrt(0.6)
    p1, w1 = np.array([-g, 0.0, g]), np.array([5.0, 8.0, 5.0]) / 9.0
    pts = np.stack(np.meshgrid(p1, p1, p1, indexing="ij"), axis=-1).reshape(-1, 3)
    wts = np.einsum("i,j,k->ijk", w1, w1, w1).ravel()
    return pts, wts


def shape_functions(xi):
    """Serendipity shape functions N (n_pts, 20) and natural derivatives dN (n_pts, 20, 3) at
    natural points ``xi`` (n_pts, 3)."""
    xi = np.atleast_2d(np.asarray(xi, dtype=float))
    c = NATURAL_COORDS
    s = xi[:, None, :] * c[None, :, :]  # ξ·ξᵢ per direction, (n_pts, 20, 3)
    one = 1.0 + s
    n = np.empty(s.shape[:2])
    dn = np.empty(s.shape)
    corner = np.all(c != 0, axis=1)
    # corners: N = ⅛ Π(1 + ξξᵢ) · (Σ ξξᵢ − 2)
    pc, oc, cc = s[:, corner], one[:, corner], c[corner]
    prod = oc.prod(axis=2)
    n[:, corner] = 0.125 * prod * (pc.sum(axis=2) - 2.0)
    for d in range(3):
        others = np.delete(oc, d, axis=2).prod(axis=2)
        dn[:, corner, d] = 0.125 * cc[:, d] * (others * (pc.sum(axis=2) - 2.0) + prod)
    # mid-edge nodes with ξᵢ = 0 in direction d0: N = ¼ (1 − ξ_d0²) Π_{d≠d0} (1 + ξ_d ξᵢ_d)
    for d0 in range(3):
        m = (c[:, d0] == 0)
        om = one[:, m]
        q = 1.0 - xi[:, d0] ** 2
        rest = np.delete(om, d0, axis=2).prod(axis=2)
        n[:, m] = 0.25 * q[:, None] * rest
        for d in range(3):
            if d == d0:
                dn[:, m, d] = -0.5 * xi[:, d0][:, None] * rest
            else:
                other = [k for k in range(3) if k not in (d, d0)][0]
                dn[:, m, d] = 0.25 * q[:, None] * c[m, d] * om[:, :, other]
    return n, dn


def elasticity_matrix(youngs_modulus: float, poisson_ratio: float) -> np.ndarray:
    """Isotropic D (6 × 6, Pa) in the Voigt order (xx, yy, zz, yz, zx, xy), engineering shear."""
    lam = youngs_modulus * poisson_ratio / ((1.0 + poisson_ratio) * (1.0 - 2.0 * poisson_ratio))
    mu = youngs_modulus / (2.0 * (1.0 + poisson_ratio))
    d = np.zeros((6, 6))
    d[:3, :3] = lam
    d[np.arange(3), np.arange(3)] += 2.0 * mu
    d[np.arange(3, 6), np.arange(3, 6)] = mu
    return d


def strain_displacement(grad):
    """B (…, 6, 60) from the physical shape-function gradients ``grad`` (…, 20, 3):
    rows (εxx, εyy, εzz, γyz, γzx, γxy), columns node-major (tx, ty, tz)."""
    b = np.zeros(grad.shape[:-2] + (6, 20, 3))
    gx, gy, gz = grad[..., 0], grad[..., 1], grad[..., 2]
    b[..., 0, :, 0] = gx
    b[..., 1, :, 1] = gy
    b[..., 2, :, 2] = gz
    b[..., 3, :, 1], b[..., 3, :, 2] = gz, gy
    b[..., 4, :, 0], b[..., 4, :, 2] = gz, gx
    b[..., 5, :, 0], b[..., 5, :, 1] = gy, gx
    return b.reshape(grad.shape[:-2] + (6, 60))


def _chunk_matrices(x, d, rho, n, dn, w):
    """Ke, Me for one chunk of element coordinates ``x`` (ne, 20, 3)."""
    jac = np.einsum("eni,gnj->egij", x, dn)  # J_ij = ∂x_i/∂ξ_j, (ne, 27, 3, 3)
    det = np.linalg.det(jac)
    require(bool(np.all(det > 0.0)), "mesh", f"min det J = {det.min():.3e}",
            "positive Jacobian at every Gauss point (node order of meshio hexahedron20)")
    grad = np.einsum("gnj,egji->egni", dn, np.linalg.inv(jac))  # ∂N/∂x_i
    b = strain_displacement(grad)  # (ne, 27, 6, 60)
    wdet = det * w  # (ne, 27)
    db = np.einsum("kl,eglj->egkj", d, b) * wdet[..., None, None]
    ne = x.shape[0]
    ke = np.matmul(b.reshape(ne, -1, 60).transpose(0, 2, 1), db.reshape(ne, -1, 60))
    m = rho * np.einsum("ga,gb,eg->eab", n, n, wdet)  # scalar mass (ne, 20, 20)
    me = np.einsum("eab,ij->eaibj", m, np.eye(3)).reshape(ne, 60, 60)
    return ke, me


def element_matrices(mesh, body):
    """Batched Ke and Me (n_elements, 60, 60) for a "hexahedron20" mesh of ``body``
    (E, ν, ρ from the body; SI units), node-major (tx, ty, tz) DOF order."""
    require(mesh.cell_type == "hexahedron20", "mesh.cell_type", mesh.cell_type, "'hexahedron20'")
    d = elasticity_matrix(body.youngs_modulus, body.poisson_ratio)
    pts, w = gauss_3x3x3()
    n, dn = shape_functions(pts)
    x = mesh.points[mesh.cells]
    ne = x.shape[0]
    ke, me = np.empty((ne, 60, 60)), np.empty((ne, 60, 60))
    for s in range(0, ne, _CHUNK):
        ke[s:s + _CHUNK], me[s:s + _CHUNK] = _chunk_matrices(x[s:s + _CHUNK], d, body.density, n, dn, w)
    return ke, me
