"""Two-node 3-D Timoshenko beam of a hollow circular section (transverse shear + rotary inertia).

Formulation and sources
    Stiffness: the exact two-node Timoshenko stiffness (J. S. Przemieniecki, *Theory of Matrix
    Structural Analysis*, McGraw-Hill 1968, ch. 5): axial EA/L, torsion GJ/L, and in each bending
    plane ``EI/((1+Φ)L³)·[[12, 6L, −12, 6L], [6L, (4+Φ)L², −6L, (2−Φ)L²], …]`` with
    Φ = 12 EI / (k G A L²).
    Mass: consistent, from the interdependent-interpolation (IIE) shape functions of
    D. Friedman and J. B. Kosmatka, "An improved two-node Timoshenko beam finite element",
    *Computers & Structures* 47(3), 473–481, 1993 — cubic deflection and quadratic section
    rotation that solve the static Timoshenko equations exactly, so they span the rigid motions
    and give exactly the stiffness above. Translational inertia ρA and rotary inertia ρI in
    bending, linear interpolation with ρA (axial) and torsional inertia ρJ (twist).
    Shear coefficient: G. R. Cowper, "The shear coefficient in Timoshenko's beam theory",
    *J. Appl. Mech.* 33, 335–340, 1966, hollow circle with m = ri/ro:
    k = 6(1+ν)(1+m²)² / [(7+6ν)(1+m²)² + (20+12ν)m²].
    Section of the Figure 11 tube: A, I (about a diameter) and J = 2I from :mod:`fem.body`.

Nodes and DOF
    Node order: the two nodes of ``mesh.cells[e]`` (a → b). DOF per node, in the global (body)
    frame: (tx, ty, tz, rx, ry, rz) — translations in m, rotations in rad, positive by the
    right-hand rule about the global axes; element matrices are node-major 12 × 12.

Local frame rule
    e1 = (x_b − x_a)/L along the element; e2 = the part of the reference vector orthogonal to
    e1, normalized, with reference global x (global y if |e1·x̂| > 0.9); e3 = e1 × e2.
    For the axial mesh of :mod:`fem.mesh.beam` (elements along +z): (e1, e2, e3) = (z, x, y).
    Local DOF (u1, u2, u3, θ1, θ2, θ3) = R (global), R with rows e1, e2, e3. In the e1–e2 plane
    the section rotation θ3 has the sense of du2/dx1; in the e1–e3 plane it is −θ2 (a positive
    θ2 turns e3 toward e1), which the sign pattern applied to the planar matrices accounts for.

Integration rule
    Stiffness closed form; bending mass by 4-point Gauss–Legendre (integrand of degree 6 in x,
    exact); axial and torsional mass closed form (ρAL/6, ρJL/6 · [[2, 1], [1, 2]]).

Units: SI — K in N/m, N, N·m (per m or rad); M in kg, kg·m, kg·m².
"""

import numpy as np

from fem.body import HollowCylinder
from fem.mesh.base import Mesh

DOFS_PER_NODE = 6
BENDING_MASS_GAUSS_POINTS = 4  # exact for the degree-6 products of cubic shape functions

# Local 12-DOF indices (node-major) of each action and the sign of each DOF relative to the
# planar convention (w, θ) with θ in the sense of dw/dx1.
_AXIAL = np.array([0, 6])
_TORSION = np.array([3, 9])
_PLANE_12 = np.array([1, 5, 7, 11])  # (u2, θ3) at a, b
_PLANE_13 = np.array([2, 4, 8, 10])  # (u3, θ2) at a, b
_PLANE_13_SIGN = np.array([1.0, -1.0, 1.0, -1.0])


def shear_coefficient(poisson_ratio: float, radius_ratio: float) -> float:
    """Cowper's (1966) shear coefficient of a hollow circle, m = ri/ro (0 = solid circle)."""
    nu, m2 = poisson_ratio, radius_ratio**2
    return 6.0 * (1.0 + nu) * (1.0 + m2) ** 2 / ((7.0 + 6.0 * nu) * (1.0 + m2) ** 2 + (20.0 + 12.0 * nu) * m2)


def shear_parameter(body: HollowCylinder, length):
    """Φ = 12 EI / (k G A L²) for element length(s) ``length`` (m); dimensionless."""
    k = shear_coefficient(body.poisson_ratio, body.ri / body.ro)
    return 12.0 * body.youngs_modulus * body.second_moment / (k * body.shear_modulus * body.area * np.square(length))


def bending_shape_functions(xi, length, phi):
    """Friedman–Kosmatka IIE shape functions at ξ = x1/L ∈ [0, 1] for nodal (w_a, θ_a, w_b, θ_b).

    Returns (N_w, N_θ), each of shape broadcast(ξ, L, Φ) + (4,): w = N_w·q, θ = N_θ·q with θ the
    section rotation in the sense of dw/dx1 and dw/dx1 − θ the (constant) shear strain.
    Plain arithmetic only, so complex ξ works (complex-step derivatives in the tests)."""
    c = 1.0 / (1.0 + phi)
    x2, x3 = xi * xi, xi * xi * xi
    n_w = np.stack([
        c * (2.0 * x3 - 3.0 * x2 - phi * xi + 1.0 + phi),
        c * length * (x3 - (2.0 + 0.5 * phi) * x2 + (1.0 + 0.5 * phi) * xi),
        -c * (2.0 * x3 - 3.0 * x2 - phi * xi),
        c * length * (x3 - (1.0 - 0.5 * phi) * x2 - 0.5 * phi * xi),
    ], axis=-1)
    d = 6.0 * c / length * (x2 - xi)
    n_t = np.stack([
        d,
        c * (3.0 * x2 - (4.0 + phi) * xi + 1.0 + phi),
        -d,
        c * (3.0 * x2 - (2.0 - phi) * xi),
    ], axis=-1)
    return n_w, n_t


def bending_stiffness(length, ei, phi) -> np.ndarray:
    """Przemieniecki's planar Timoshenko stiffness (…, 4, 4) for (w_a, θ_a, w_b, θ_b)."""
    L = np.asarray(length, dtype=float)
    p = np.broadcast_to(phi, L.shape)
    one = np.ones_like(L)
    k = np.stack([
        np.stack([12.0 * one, 6.0 * L, -12.0 * one, 6.0 * L], -1),
        np.stack([6.0 * L, (4.0 + p) * L**2, -6.0 * L, (2.0 - p) * L**2], -1),
        np.stack([-12.0 * one, -6.0 * L, 12.0 * one, -6.0 * L], -1),
        np.stack([6.0 * L, (2.0 - p) * L**2, -6.0 * L, (4.0 + p) * L**2], -1),
    ], -2)
    return (ei / ((1.0 + p) * L**3))[..., None, None] * k


def bending_mass(length, rho_a, rho_i, phi) -> np.ndarray:
    """Consistent planar mass (…, 4, 4): ∫₀ᴸ (ρA N_wᵀN_w + ρI N_θᵀN_θ) dx1 by Gauss–Legendre."""
    L = np.asarray(length, dtype=float)
    p = np.broadcast_to(phi, L.shape)
    g, w = np.polynomial.legendre.leggauss(BENDING_MASS_GAUSS_POINTS)
    xi, w = 0.5 * (g + 1.0), 0.5 * w
    n_w, n_t = bending_shape_functions(xi[:, None], L[None, :], p[None, :])  # (q, ne, 4)
    m = rho_a * np.einsum("q,qei,qej->eij", w, n_w, n_w) + rho_i * np.einsum("q,qei,qej->eij", w, n_t, n_t)
    return L[:, None, None] * m


def local_frames(points: np.ndarray, cells: np.ndarray):
    """Element lengths (ne,) in m and rotations R (ne, 3, 3) with rows e1, e2, e3 (see the module rule)."""
    axis = points[cells[:, 1]] - points[cells[:, 0]]
    length = np.linalg.norm(axis, axis=1)
    e1 = axis / length[:, None]
    ref = np.where((np.abs(e1[:, 0]) > 0.9)[:, None], np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    e2 = ref - np.sum(ref * e1, axis=1)[:, None] * e1
    e2 /= np.linalg.norm(e2, axis=1)[:, None]
    return length, np.stack([e1, e2, np.cross(e1, e2)], axis=1)


def _place(local: np.ndarray, idx: np.ndarray, block: np.ndarray, sign=None) -> None:
    """Add the planar/rod ``block`` (ne, k, k) at local DOF ``idx`` with optional DOF signs."""
    if sign is not None:
        block = block * np.outer(sign, sign)
    local[:, idx[:, None], idx[None, :]] += block


def _to_global(local: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """Tᵀ A T with T = blockdiag(R, R, R, R): (ne, 12, 12) local → global."""
    a = local.reshape(-1, 4, 3, 4, 3)
    return np.einsum("epi,eapbq,eqj->eaibj", rot, a, rot).reshape(-1, 12, 12)


def element_matrices(mesh: Mesh, body: HollowCylinder):
    """Batched stiffness and consistent mass (n_elements, 12, 12), global frame, node-major
    DOF (tx, ty, tz, rx, ry, rz) per node; SI units (N/m … and kg …)."""
    length, rot = local_frames(mesh.points, mesh.cells)
    e, g, rho = body.youngs_modulus, body.shear_modulus, body.density
    a, i, j = body.area, body.second_moment, body.polar_moment
    phi = shear_parameter(body, length)
    ne = length.shape[0]
    rod_k = np.array([[1.0, -1.0], [-1.0, 1.0]])  # × EA/L or GJ/L
    rod_m = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0  # × ρAL or ρJL (linear interpolation)

    k = np.zeros((ne, 12, 12))
    _place(k, _AXIAL, np.multiply.outer(e * a / length, rod_k))
    _place(k, _TORSION, np.multiply.outer(g * j / length, rod_k))
    kb = bending_stiffness(length, e * i, phi)
    _place(k, _PLANE_12, kb)
    _place(k, _PLANE_13, kb, _PLANE_13_SIGN)

    m = np.zeros((ne, 12, 12))
    _place(m, _AXIAL, np.multiply.outer(rho * a * length, rod_m))
    _place(m, _TORSION, np.multiply.outer(rho * j * length, rod_m))
    mb = bending_mass(length, rho * a, rho * i, phi)
    _place(m, _PLANE_12, mb)
    _place(m, _PLANE_13, mb, _PLANE_13_SIGN)
    return _to_global(k, rot), _to_global(m, rot)
