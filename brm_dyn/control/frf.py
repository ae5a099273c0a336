"""Frequency responses of the damped linear models (issue 19): the spacecraft's transfer from the
torque on it to the pointing error and to the modal coordinates, and each body's interface-force
transfer at A.

Spacecraft (the second-order model of :mod:`brm_dyn.control.linear`, Eq 16/22 about B* with the
gimbal angle α frozen; t frame; modal damping ζ per mode)::

    (−ω² M + jω D + K) x(jω) = [u; 0],   x = (θ, η),   D = diag(0₃, 2ζΩ),  K = diag(0₃, Ω²)

with u the torque on the spacecraft (N·m; the wheels apply u = −ḣ_W, so the transfer from the
wheel-torque command ḣ_W is the negative). θ is the rotation of the transmitter frame (rad), the
pointing error when the command is fixed; η the modal coordinates (unit modal mass, kg^½·m,
transmitter first). The rigid double integrator makes |θ/u| ~ 1/(ω² I) as ω → 0: ω must be > 0.

Body at its attachment point A (its Craig–Bampton pair about A, cantilever modes Ω_k, ζ_k): the
interface force F_A (N, N·m; tx..rz in the body frame) needed to move A with the acceleration Ü_A
(m/s², rad/s²), the *apparent mass*::

    F_A = M_app(jω) Ü_A,   M_app = M_AR + Σ_k M_AE[k]ᵀ M_AE[k] ω² / (Ω_k² − ω² + 2jζ_kΩ_kω)

(the modal rows q̈ + 2ζΩq̇ + Ω²q = −M_AE Ü_A eliminated). It tends to M_AR as ω → 0 and peaks at
the cantilever frequencies, as a base-shake test shows. pyyeti's ``cb.cbtf`` (the tests' check)
computes the same from the matrices.
"""

from dataclasses import dataclass

import numpy as np

from brm_dyn.control.linear import _mode_names, _second_order
from brm_dyn.errors import ControlInputError, check
from brm_dyn.plant import Plant
from modal_data.formats.craig_bampton import modal_damping_ratios
from modal_data.modal_set import DOF_NAMES


def _frequencies(omega_rad_s) -> np.ndarray:
    w = np.atleast_1d(np.asarray(omega_rad_s, float))
    check(w.ndim == 1 and w.size > 0 and bool(np.all(np.isfinite(w))) and bool(np.all(w > 0)), ControlInputError,
          "omega_rad_s", w.tolist()[:4], "a 1-D array of finite frequencies > 0 (rad/s)")
    return w


@dataclass(frozen=True)
class PlantResponse:
    """H(jω) of the spacecraft: ``theta`` (n_ω, 3, 3) rad/(N·m), row = θ axis, column = torque
    axis; ``eta`` (n_ω, n_modes, 3) kg^½·m/(N·m); ``omega_rad_s`` (n_ω,); names of the rows."""

    omega_rad_s: np.ndarray
    theta: np.ndarray
    eta: np.ndarray
    modes: tuple
    alpha_rad: float
    damping_ratio: np.ndarray


def plant_response(plant: Plant, omega_rad_s, alpha: float = 0.0, zeta=0.0) -> PlantResponse:
    """The spacecraft's θ/u and η/u (module doc) at the frequencies ``omega_rad_s`` (rad/s, > 0),
    gimbal angle ``alpha`` (rad), modal damping ``zeta`` (scalar or per mode, both bodies)."""
    w = _frequencies(omega_rad_s)
    M, Dmp, K, _ = _second_order(plant, alpha, zeta)
    rhs = np.zeros((M.shape[0], 3))
    rhs[:3] = np.eye(3)
    x = np.linalg.solve(-(w**2)[:, None, None] * M + 1j * w[:, None, None] * Dmp + K, rhs)
    return PlantResponse(w, x[:, :3], x[:, 3:], tuple(_mode_names(plant)), float(alpha), plant.modal_damping(zeta))


def apparent_mass(modal_set, omega_rad_s, zeta=0.0, n_modes: int | None = None) -> np.ndarray:
    """M_app(jω) (n_ω, 6, 6) of a body about A (module doc): F_A per unit Ü_A, rows and columns
    tx ty tz rx ry rz (kg, kg·m, kg·m²); ``modal_set`` an FE set about A with M_AR, unit modal
    mass; ``zeta`` ζ per mode (scalar or (n,)); ``n_modes`` the first modes only (default all)."""
    ms = modal_set
    check(ms.coupling.point == "A" and ms.M_AR is not None and tuple(ms.coupling.columns) == DOF_NAMES,
          ControlInputError, f"{ms.name}.coupling", ms.coupling.point, "an FE set about A with a 6 × 6 M_AR")
    n = ms.n_modes if n_modes is None else n_modes
    check(isinstance(n, (int, np.integer)) and 1 <= n <= ms.n_modes, ControlInputError, "n_modes", n,
          f"1…{ms.n_modes} (the set's modes)")
    w = _frequencies(omega_rad_s)
    z = modal_damping_ratios(n, zeta)
    om = ms.omega_rad_s[:n]
    gain = w[:, None] ** 2 / (om**2 - w[:, None] ** 2 + 2j * z * om * w[:, None])  # (n_ω, n)
    return ms.M_AR[None] + np.einsum("ki,wk,kj->wij", ms.M_AE[:n], gain, ms.M_AE[:n])
