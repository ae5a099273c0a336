"""A small, physically consistent FE-like modal set built in numpy (no fem import).

A chain of nodes along the body axis t3 (z), 6 DOF per node (tx ty tz rx ry rz, node-major),
joined by 'line' elements whose stiffness acts on the relative deformation
    e = (u_j − u_i − θ_i × (x_j − x_i),  θ_j − θ_i)
through a random SPD 6 × 6 spring, so rigid motions cost no strain; lumped node masses with
rotary inertia. Node 0 at z = 0 is the attachment point A (its 6 DOF are the A set of Eq 11).
Eq 12–13: Φ_R = −K_II⁻¹ K_IA, Φ_E from the cantilever eigenproblem (unit modal mass),
M_AE = Φ_Eᵀ M_II Φ_R + Φ_Eᵀ M_IA, M_AR = Φ_Rᵀ M_II Φ_R + M_AI Φ_R + Φ_Rᵀ M_IA + M_AA.
"""

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from modal_data import ModalSet, ModeShapes, apply_mode_sign_rule, effective_mass_fraction
from modal_data.io import write_modal_set
from modal_data.thesis import thesis_modal_sets

N_NODES = 6
NODE_MASS_KG = 50.0
NODE_ROTARY_INERTIA_KG_M2 = 5.0


def _cross_matrix(d):
    """S(d) with S(d) v = d × v."""
    return np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])


def chain_matrices(seed: int, n_nodes: int = N_NODES):
    """(points, cells, K, M) of the spring chain; K in N/m, N/rad, N·m/rad; M in kg, kg·m²."""
    rng = np.random.default_rng(seed)
    points = np.column_stack([np.zeros(n_nodes), np.zeros(n_nodes), np.linspace(0.0, 4.0, n_nodes)])
    cells = np.column_stack([np.arange(n_nodes - 1), np.arange(1, n_nodes)])
    n_dof = 6 * n_nodes
    K = np.zeros((n_dof, n_dof))
    scale = np.sqrt(np.array([1e6, 1e6, 2e6, 1e5, 1e5, 2e5]))
    eye = np.eye(3)
    for i, j in cells:
        B = np.zeros((6, 12))
        B[:3, :3], B[:3, 3:6], B[:3, 6:9] = -eye, _cross_matrix(points[j] - points[i]), eye
        B[3:, 3:6], B[3:, 9:] = -eye, eye
        a = rng.normal(size=(6, 6))
        k = scale[:, None] * (a @ a.T / 6.0 + np.eye(6)) * scale[None, :]
        dofs = np.r_[6 * i:6 * i + 6, 6 * j:6 * j + 6]
        K[np.ix_(dofs, dofs)] += B.T @ k @ B
    M = np.diag(np.tile([NODE_MASS_KG] * 3 + [NODE_ROTARY_INERTIA_KG_M2] * 3, n_nodes))
    return points, cells, K, M


def rigid_field(points, point=(0.0, 0.0, 0.0)):
    """n_dof × 6 rigid motions about ``point``: u = t + θ × (x − point), rotations θ."""
    blocks = []
    for x in points:
        top = np.hstack([np.eye(3), -_cross_matrix(x - np.asarray(point))])
        blocks.append(np.vstack([top, np.hstack([np.zeros((3, 3)), np.eye(3)])]))
    return np.vstack(blocks)


def build_fe_set(seed: int = 0, n_modes: int = 4, body: str = "transmitter") -> ModalSet:
    points, cells, K, M = chain_matrices(seed)
    n_dof = K.shape[0]
    a, i = np.arange(6), np.arange(6, n_dof)  # node 0 = attachment A
    K_II, K_IA = K[np.ix_(i, i)], K[np.ix_(i, a)]
    M_II, M_IA, M_AA = M[np.ix_(i, i)], M[np.ix_(i, a)], M[np.ix_(a, a)]
    lam, phi = scipy.linalg.eigh(K_II, M_II, subset_by_index=(0, n_modes - 1))
    phi_R = -np.linalg.solve(K_II, K_IA)
    M_AE = phi.T @ M_II @ phi_R + phi.T @ M_IA
    M_AR = phi_R.T @ M_II @ phi_R + M_IA.T @ phi_R + phi_R.T @ M_IA + M_AA
    M_AR = 0.5 * (M_AR + M_AR.T)
    phi_E_nodes = np.zeros((n_modes, n_dof))
    phi_E_nodes[:, i] = phi.T
    phi_R_nodes = np.zeros((6, n_dof))
    phi_R_nodes[:, i], phi_R_nodes[:, a] = phi_R.T, np.eye(6)
    omega = np.sqrt(lam)
    gm = np.einsum("ik,ij,jk->k", phi, M_II, phi)
    ms = ModalSet(
        name=f"{body}.beam", body=body, model="beam", source="fem",
        frequencies_hz=omega / (2.0 * np.pi),
        generalized_mass=gm,
        generalized_stiffness=np.einsum("ik,ij,jk->k", phi, K_II, phi),
        M_AE=M_AE, M_AR=M_AR,
        mode_types=tuple(f"chain_{k + 1}" for k in range(n_modes)),
        effective_mass_fraction=effective_mass_fraction(M_AE, M_AR),
        geometry={"length": 4.0, "n_nodes": N_NODES},
        material={"node_mass": NODE_MASS_KG, "node_rotary_inertia": NODE_ROTARY_INERTIA_KG_M2},
        mesh={"family": "beam", "level": "test", "counts": {"n_elements": N_NODES - 1},
              "n_nodes": N_NODES, "n_elements": N_NODES - 1, "n_dof": n_dof},
        attachment={"region": "node 0", "point": [0.0, 0.0, 0.0]},
        checks={"unit_modal_mass": {"value": float(np.max(np.abs(gm - 1.0))), "limit": 1e-10, "passed": True}},
        provenance={"generator": "tests/modal_data/conftest.py", "seed": seed},
        shapes=ModeShapes(points=points, cells=cells, cell_type="line",
                          phi_E=phi_E_nodes.reshape(n_modes, N_NODES, 6),
                          phi_R=phi_R_nodes.reshape(6, N_NODES, 6)),
    )
    return apply_mode_sign_rule(ms)


def hex20_set(fe_set: ModalSet, seed: int) -> ModalSet:
    """``fe_set``'s numbers on one hex20 brick (unit cube, meshio node order) with random
    3-component shapes: a solid-like set for the writers of node-level files."""
    corners = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    edges = [(0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4), (0, 4), (1, 5), (2, 6), (3, 7)]
    points = np.vstack([corners, [(corners[a] + corners[b]) / 2 for a, b in edges]])
    rng = np.random.default_rng(seed)
    shapes = ModeShapes(points=points, cells=np.arange(20)[None, :], cell_type="hexahedron20",
                        phi_E=rng.normal(size=(fe_set.n_modes, 20, 3)), phi_R=rng.normal(size=(6, 20, 3)))
    return apply_mode_sign_rule(dataclasses.replace(fe_set, name="transmitter.solid", model="solid", shapes=shapes))


@pytest.fixture(scope="session")
def fe_set() -> ModalSet:
    return build_fe_set()


@pytest.fixture
def make_fe_set():
    """Factory: ``make_fe_set(seed=…, n_modes=…)`` builds another consistent set."""
    return build_fe_set


@pytest.fixture
def written_fe_set(tmp_path, fe_set):
    """The JSON path of ``fe_set`` freshly written in a temporary directory."""
    return write_modal_set(tmp_path, fe_set)


@pytest.fixture(scope="session")
def thesis_sets() -> dict:
    return thesis_modal_sets()
