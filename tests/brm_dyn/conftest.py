"""Shared fixtures: FE-like modal sets built without fem.

A small space truss (three triangular layers above a rigid base plate, each side face braced,
so the cantilever is statically determinate and stiff in every direction), lumped node masses,
base points slaved to the attachment point A = (0, 0, 0) by the rigid-plate relation
u_P = u_A + θ_A × (P − A). Eq 13 is evaluated in numpy: Φ_R = −K_II⁻¹ K_IA,
Φ_E from the cantilever eigenproblem with Φ_Eᵀ M_II Φ_E = 1, M_AE = Φ_Eᵀ M_II Φ_R,
M_AR = Φ_Rᵀ M_II Φ_R + M_AA (M_IA = 0, lumped), so Σ_k M_AE,kᵀ M_AE,k ≤ M_AR.
"""

from dataclasses import dataclass

import numpy as np
import pytest
import scipy.linalg

from modal_data.rigid_body import skew
from brm_dyn.inertia import rigid_body_from_mass_matrix
from brm_dyn.layout import side_by_side_layout
from modal_data.modal_set import ModalSet

N_LAYERS, RADIUS_M, HEIGHT_M = 3, 1.0, 1.3


@dataclass
class TrussBody:
    modal_set: ModalSet
    M_full: np.ndarray  # DOF (u_I, u_A), u_A = 6 DOF at A
    K_full: np.ndarray
    n_interior: int


def _points():
    layers = []
    for j in range(N_LAYERS + 1):
        ang = np.radians([90.0, 210.0, 330.0]) + 0.2 * j  # twist: no repeated frequencies
        layers.append(np.column_stack([RADIUS_M * np.cos(ang), RADIUS_M * np.sin(ang),
                                       np.full(3, j * HEIGHT_M)]))
    return layers


def _bars():
    """(layer_a, node_a, layer_b, node_b): triangle sides, verticals, one diagonal per face."""
    bars = []
    for j in range(1, N_LAYERS + 1):
        bars += [(j, i, j, (i + 1) % 3) for i in range(3)]
        bars += [(j, i, j - 1, i) for i in range(3)] + [(j, i, j - 1, (i + 1) % 3) for i in range(3)]
    return bars


def build_truss(name: str, node_mass_kg: float, bar_stiffness_n_m: float, plate_mass_kg: float,
                plate_inertia_kg_m2: float) -> TrussBody:
    layers = _points()
    n_i = 3 * N_LAYERS
    n = 3 * n_i + 6
    K = np.zeros((n, n))
    for la, a, lb, b in _bars():
        pa, pb = layers[la][a], layers[lb][b]
        e = (pb - pa) / np.linalg.norm(pb - pa)
        g = np.zeros((1, n))  # elongation = eᵀ (u_b − u_a)
        for layer, node, sign in ((la, a, -1.0), (lb, b, 1.0)):
            p = layers[layer][node]
            if layer == 0:  # base point on the rigid plate: u_P = u_A − S(P − A) θ_A
                g[0, 3 * n_i:] += sign * e @ np.hstack([np.eye(3), -skew(p)])
            else:
                k = 3 * ((layer - 1) * 3 + node)
                g[0, k:k + 3] += sign * e
        K += bar_stiffness_n_m * g.T @ g
    M = np.zeros((n, n))
    M[:3 * n_i, :3 * n_i] = node_mass_kg * np.eye(3 * n_i)
    M[3 * n_i:, 3 * n_i:] = np.diag([plate_mass_kg] * 3 + [plate_inertia_kg_m2] * 2 + [2 * plate_inertia_kg_m2])
    I, A = slice(0, 3 * n_i), slice(3 * n_i, n)
    phi_R = -np.linalg.solve(K[I, I], K[I, A])
    w2, phi_E = scipy.linalg.eigh(K[I, I], M[I, I])
    m_ae = phi_E.T @ M[I, I] @ phi_R + phi_E.T @ M[I, A]
    m_ar = phi_R.T @ M[I, I] @ phi_R + M[A, I] @ phi_R + phi_R.T @ M[I, A] + M[A, A]
    f = np.sqrt(w2) / (2 * np.pi)
    ms = ModalSet(name=f"{name}.truss", body=name, model="truss", source="fem", frequencies_hz=f,
                  generalized_mass=np.ones(f.size), generalized_stiffness=w2, M_AE=m_ae,
                  M_AR=0.5 * (m_ar + m_ar.T), mode_types=("truss",) * f.size)
    return TrussBody(ms, M, K, 3 * n_i)


@pytest.fixture(scope="session")
def trusses():
    return {"transmitter": build_truss("transmitter", 200.0, 4.0e6, 150.0, 60.0),
            "receiver": build_truss("receiver", 85.0, 3.0e6, 60.0, 25.0)}


@pytest.fixture(scope="session")
def truss_sets(trusses):
    return {b: t.modal_set for b, t in trusses.items()}


@pytest.fixture(scope="session")
def truss_layout(truss_sets):
    rb = {b: rigid_body_from_mass_matrix(s.M_AR) for b, s in truss_sets.items()}
    return side_by_side_layout({b: r.mass_kg for b, r in rb.items()},
                               {b: r.cm_offset_m for b, r in rb.items()}, spacing_m=3.0)
