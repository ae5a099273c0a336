"""20-node serendipity hexahedron (3-D isotropic linear elasticity), consistent mass.

Formulation: isoparametric displacement element with the quadratic serendipity shape functions
(Zienkiewicz, Taylor & Zhu, *The Finite Element Method: Its Basis and Fundamentals*, 7th ed.,
§6.6 / Table 6.4; Bathe, *Finite Element Procedures*, 1996, §5.3, Fig. 5.5); stiffness
Ke = ∫ Bᵀ D B dV and consistent mass Me = ρ ∫ Nᵀ N dV. It is the same element as CalculiX's
C3D20 (full integration), against which ``tests/modal_data/test_calculix.py`` checks it.

The stiffness is evaluated with the isotropic identity (Lamé λ, μ), mathematically identical
to Bᵀ D B for the isotropic D and several times cheaper than forming B:
    K_{ai,bj} = λ H_{ai,bj} + μ H_{aj,bi} + μ δ_ij Σ_k H_{ak,bk},
    H_{ak,bl} = Σ_gp w det J ∂_k N_a ∂_l N_b,
one (60 × 27)·(27 × 60) product per element (a, b nodes; i, j, k, l axes). The mass is the
20 × 20 scalar matrix ρ Σ_gp w det J N_a N_b, ⊗ I3 (returned as such, :class:`fem.assembly.NodeScalar`;
the assembly places it on the tx, ty, tz components).

Node order: meshio "hexahedron20" = VTK quadratic hexahedron = Abaqus/CalculiX C3D20:
corners 0–7 at the natural coordinates (ξ, η, ζ) of ``fem.mesh.node_order.HEX20_NATURAL_COORDS``, then the mid-edge
nodes of edges 0-1, 1-2, 2-3, 3-0, 4-5, 5-6, 6-7, 7-4, 0-4, 1-5, 2-6, 3-7.

DOF order: 3 per node (tx, ty, tz), translations in m along the body-frame axes; element DOF
vectors are node-major, index = 3·local_node + component (matches :mod:`fem.assembly`).

Material: σ_ij = λ δ_ij ε_kk + 2μ ε_ij, λ = Eν/((1+ν)(1−2ν)), μ = E/(2(1+ν)); tension positive.

Integration: full 3 × 3 × 3 Gauss–Legendre (points 0, ±√(3/5); weights 8/9, 5/9) for both K
and M, as C3D20 does. It integrates the mass of an affine element exactly.

Units: SI — coordinates m, E in Pa, ρ in kg/m³; K in N/m, M in kg.
"""

import numpy as np

from fem.assembly import NodeScalar
from fem.element.chunks import for_each_chunk
from fem.errors import require
from fem.mesh.node_order import HEX20_NATURAL_COORDS

DOFS_PER_NODE = 3

_CHUNK = 512  # elements per batch: ~0.1 MB of gradient and H work arrays per element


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
    c = HEX20_NATURAL_COORDS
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


def lame_parameters(youngs_modulus: float, poisson_ratio: float) -> tuple[float, float]:
    """Lamé constants (λ, μ) in Pa of the isotropic material (E in Pa, ν)."""
    lam = youngs_modulus * poisson_ratio / ((1.0 + poisson_ratio) * (1.0 - 2.0 * poisson_ratio))
    return lam, youngs_modulus / (2.0 * (1.0 + poisson_ratio))


def physical_gradients(x, dn):
    """Shape-function gradients ∂N_a/∂x_i (ne, n_pts, 20, 3) and det J (ne, n_pts) for element
    coordinates ``x`` (ne, 20, 3) in m and natural derivatives ``dn`` (n_pts, 20, 3)."""
    jac = np.matmul(x.transpose(0, 2, 1)[:, None], dn)  # J_ij = ∂x_i/∂ξ_j, (ne, n_pts, 3, 3)
    r0, r1, r2 = jac[..., 0, :], jac[..., 1, :], jac[..., 2, :]
    # closed-form 3 × 3 inverse (columns r1×r2, r2×r0, r0×r1 over det): ~4× faster than LAPACK here
    cof = np.stack([np.cross(r1, r2), np.cross(r2, r0), np.cross(r0, r1)], axis=-1)
    det = np.einsum("...j,...j->...", r0, cof[..., 0])
    require(bool(np.all(det > 0.0)), "mesh", f"min det J = {det.min():.3e}",
            "positive Jacobian at every Gauss point (node order of meshio hexahedron20)")
    return np.matmul(dn, cof / det[..., None, None]), det


def _stiffness_chunk(x, lam, mu, dn, w, out):
    """Write Ke of the elements with coordinates ``x`` (ne, 20, 3) into ``out`` (ne, 60, 60)
    by the isotropic identity (module docstring); return w·det J (ne, n_pts) for the mass."""
    ne = x.shape[0]
    grad, det = physical_gradients(x, dn)
    wdet = det * w
    g = grad.reshape(ne, -1, 60)  # column 3·a + k holds ∂N_a/∂x_k
    h = np.matmul((g * wdet[..., None]).transpose(0, 2, 1), g).reshape(ne, 20, 3, 20, 3)
    k = out.reshape(ne, 20, 3, 20, 3)  # (e, a, i, b, j) view of the output
    np.multiply(h, lam, out=k)  # λ H_{ai,bj}
    k += mu * h.transpose(0, 1, 4, 3, 2)  # μ H_{aj,bi}
    tr = mu * np.einsum("eakbk->eab", h)  # μ Σ_k H_{ak,bk}
    for i in range(3):
        k[:, :, i, :, i] += tr
    return wdet


def element_matrices(mesh, body):
    """Batched Ke (n_elements, 60, 60) and Me (a :class:`fem.assembly.NodeScalar`: the scalar
    20 × 20 mass per element, ⊗ I3) for a "hexahedron20" mesh of ``body`` (E, ν, ρ from the
    body; SI units), node-major (tx, ty, tz) DOF order."""
    require(mesh.cell_type == "hexahedron20", "mesh.cell_type", mesh.cell_type, "'hexahedron20'")
    lam, mu = lame_parameters(body.youngs_modulus, body.poisson_ratio)
    pts, w = gauss_3x3x3()
    n, dn = shape_functions(pts)
    x = mesh.points[mesh.cells]
    ne = x.shape[0]
    ke, wdet = np.empty((ne, 60, 60)), np.empty((ne, len(w)))

    def kernel(s: slice):
        wdet[s] = _stiffness_chunk(x[s], lam, mu, dn, w, ke[s])

    for_each_chunk(kernel, ne, _CHUNK)
    m = body.density * wdet @ (n[:, :, None] * n[:, None, :]).reshape(len(w), -1)  # ρ Σ w detJ N_a N_b
    return ke, NodeScalar(m.reshape(ne, 20, 20), DOFS_PER_NODE)  # ⊗ I3: the same mass for tx, ty, tz
