"""Eq 12, 15–18: a free-free mode of the spacecraft expanded onto each body's mesh.

A root x of Eq 25 (:mod:`brm_dyn.freefree.eigen`) holds, in Eq 24's order, each body's cantilever
modal coordinates q_τ (n_τ), q_ρ (n_ρ) and the rigid DOF U (6: tx ty tz rx ry rz of {B} at
B*; m, rad). Body b's attachment moves by U_A = T_b(α) U (Eq 15, 17, 18: its own body frame,
about its A), and its nodes by Eq 12

    u_b(ξ) = Φ_R,b(ξ) U_A + Φ_E,b(ξ) q_b        (body frame components),

with the set's node-level constraint modes Φ_R (the rigid motions about A for a rigid
interface) and cantilever modes Φ_E (:class:`modal_data.modal_set.ModeShapes`). A body point ξ
sits at x_B = R_b ξ + t_b in {B} and its displacement turns by R_b: R_τ = 1, t_τ = origin_τ;
R_ρ = ᵗC^ρ(α), t_ρ = ᵗC^ρ(α) origin_ρ (Eq 14, 18; :mod:`brm_dyn.layout`). Translations in m
and rotations in rad per unit modal amplitude of x (|xᵀ M x| = 1).
"""

from dataclasses import dataclass

import numpy as np

from brm_dyn.errors import FreeFreeInputError, check
from brm_dyn.spacecraft.frames import rotation_rho_from_B
from brm_dyn.spacecraft.layout import BODIES, Layout
from brm_dyn.spacecraft.transforms import body_transformation

N_RIGID = 6


def body_placement(layout: Layout, body: str, alpha_rad) -> tuple:
    """(R, t): body frame → {B} at gimbal angle(s) ``alpha_rad``, x_B = R ξ + t (m); module
    docstring. Shapes alpha.shape + (3, 3) and alpha.shape + (3,)."""
    alpha = np.asarray(alpha_rad, dtype=float)
    rotation = (np.broadcast_to(np.eye(3), alpha.shape + (3, 3)) if body == "transmitter"
                else np.swapaxes(rotation_rho_from_B(alpha), -1, -2))
    return rotation, rotation @ layout.placement(body).origin_m


@dataclass(frozen=True)
class BodyMotion:
    """One body's share of free-free modes at n_α angles, K modes each: ``q`` (n_α, K, n_b) its
    cantilever modal coordinates, ``U_A`` (n_α, K, 6) its attachment motion about A in its body
    frame (Eq 15), and its placement ``rotation`` (n_α, 3, 3), ``translation`` (n_α, 3) m,
    body frame → {B}."""

    q: np.ndarray
    U_A: np.ndarray
    rotation: np.ndarray
    translation: np.ndarray

    def at(self, i: int) -> "BodyMotion":
        """The motion at angle index ``i`` only (n_α = 1)."""
        return BodyMotion(self.q[i:i + 1], self.U_A[i:i + 1], self.rotation[i:i + 1], self.translation[i:i + 1])

    def displacement(self, phi_E: np.ndarray, phi_R: np.ndarray) -> np.ndarray:
        """Eq 12 at the nodes, body frame: Φ_R U_A + Φ_E q for node-level arrays ``phi_E``
        (≥ n_b, n_nodes, n_comp) and ``phi_R`` (6, n_nodes, n_comp); returns
        (n_α, K, n_nodes, n_comp)."""
        n = self.q.shape[-1]
        check(phi_E.shape[0] >= n and phi_R.shape[0] == N_RIGID and phi_E.shape[1:] == phi_R.shape[1:],
              FreeFreeInputError, "phi_E, phi_R (shapes)", (phi_E.shape, phi_R.shape),
              f"(≥ {n}, n_nodes, n_comp) and (6, n_nodes, n_comp)")
        return np.tensordot(self.U_A, phi_R, axes=1) + np.tensordot(self.q, phi_E[:n], axes=1)

    def in_spacecraft_frame(self, i: int, points: np.ndarray, displacement: np.ndarray) -> tuple:
        """(positions, translations) in {B} (m) at angle index ``i`` of body-frame ``points``
        (n, 3) and the translational part of a body-frame ``displacement`` (..., n, ≥ 3)."""
        r = self.rotation[i]
        return points @ r.T + self.translation[i], displacement[..., :3] @ r.T


def expand_modes(modes, layout: Layout, alpha_rad, n_modes: dict) -> dict:
    """Split free-free modes onto the two bodies (module docstring).

    Parameters
    ----------
    modes : (n_α, n_τ + n_ρ + 6, K) Eq 25 modes in Eq 24's order (``FreeFreeResult.modes``, or
        a selection of its columns).
    layout : the :class:`~brm_dyn.spacecraft.layout.Layout` they were solved with.
    alpha_rad : (n_α,) their gimbal angles (rad).
    n_modes : {body: n_b}, the cantilever modes each body contributed.

    Returns
    -------
    {body: BodyMotion}."""
    x = np.asarray(modes, dtype=float)
    alpha = np.atleast_1d(np.asarray(alpha_rad, dtype=float))
    n_t, n_r = (n_modes[b] for b in BODIES)
    check(x.ndim == 3 and x.shape[:2] == (alpha.size, n_t + n_r + N_RIGID), FreeFreeInputError,
          "modes (shape)", x.shape, f"({alpha.size}, {n_t + n_r + N_RIGID}, K): n_α, n_τ + n_ρ + 6, modes")
    x = np.swapaxes(x, 1, 2)  # (n_α, K, N)
    U = x[..., n_t + n_r:]
    q = {"transmitter": x[..., :n_t], "receiver": x[..., n_t:n_t + n_r]}
    return {b: BodyMotion(q[b], np.einsum("aij,akj->aki", body_transformation(layout, b, alpha), U),
                          *body_placement(layout, b, alpha)) for b in BODIES}
