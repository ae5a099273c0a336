"""Nonlinear rigid + flexible simulation of the BRM spacecraft (thesis Eq 1–10, 22–23).

Frames and units: {B} = t frame of the transmitter τ at the system CM B*; the receiver ρ is
{B} turned by the gimbal angle α about t1 (brm_dyn.frames, Eq 18). Vectors in t components;
rad, rad/s, N·m, N·m·s, kg·m². Quaternions scalar last, q = (e sin(φ/2), cos(φ/2)), giving
the attitude of t relative to inertial; C(q) = (q4² − |q_v|²) 1 + 2 q_v q_vᵀ − 2 q4 S(q_v)
maps inertial to t components; kinematics q̇ = ½ (q4 ω − ω × q_v, −ω·q_v) (Wie).

Rotation-only model about B* (the Eq 24 "3 rigid DOF" variant; B* is held fixed, so the
angular momentum about B* is conserved exactly — a force at B* has no moment about it):

    H = I_S(α) ω + J_ρ(α) α̇ t1 + C_τᵀ q̇_τ + C_ρ(α)ᵀ q̇_ρ + h_W          (Eq 2–3 + modal part)
    dH/dt|_t + ω × H = 0   (no external torque; the wheel and gimbal torques are internal)

with I_S = I_τ* + J_ρ(α) (II.B.1; I_τ*, J_ρ the bodies' inertias about B*; J_ρ(α) = ᵗC^ρ J′_ρ
^ρC^t, so İ_ρ = dJ_ρ/dα α̇) and C_b the rotation columns (rx, ry, rz) of each body's M_AEO
(Eq 16–18, about B* in {B}). Expanding the derivative gives Eq 6 (with −ḣ_W as M_C) plus the
flexibility feedback torque T_flex = −(C_τᵀ q̈_τ + C_ρᵀ q̈_ρ), i.e. Eq 23's T_reaction without
its M_ARO Ü term (that is I_S ω̇, already on the left of Eq 6). Eq 22/23's modal rows:

    q̈_τ = −C_τ ω̇ − ω_τ² q_τ,   q̈_ρ = −C̃_ρ d/dt(R ω_ρ) − ω_ρ² q_ρ,   ω_ρ = ω + α̇ t1   (Eq 7)

where C_ρ = C̃_ρ R, R = ^ρC^t(α) for an FE set (the coupling is fixed in the receiver), or
R = 1 for the thesis set (Figure 14 used for every α, as the thesis states). The algebraic
loop of Eq 22 (Ü needs q̈, q̈ needs Ü) is solved exactly: (I_S − Σ C_bᵀ C_b) ω̇ = …, which
needs the effective inertia I_S − Σ C_bᵀ C_b positive definite — false for the unscaled
Figure 14 coupling (brm_dyn.thesis_case), so ``thesis_plant`` takes a ``coupling_scale``.

Gimbal: α̈(t) is prescribed (Eq 10), the gimbal motor supplying whatever internal torque
that takes. Command: ω̇_c(t) from Eq 10, q_c and ω_c integrated with the same kinematics.
Control (brm_dyn.control, Eq 8): ḣ_W = H_i(s)[k_i (q_iE q_4E + τ_i ω_iE)] − M_ff with the
error quaternion q_E = attitude relative to the command (C(q_E) = C(q) C(q_c)ᵀ), ω_E = ω − ω_c,
optional compensators H_i per axis, and an optional Eq 5 feedforward M_ff (``Feedforward``);
the wheels torque the spacecraft by −ḣ_W, so the total H above is conserved even with control.

Modal coordinates (the thesis's q_τ, q_ρ) are called ``eta`` in code to keep them apart from
the quaternion; unit modal mass, units kg^½·rad-equivalent (Eq 12).
"""

import enum
from dataclasses import dataclass, field

import numpy as np
import scipy.integrate

from brm_dyn.control import PDLaw, cascade
from brm_dyn.coupling import bound_ratio, thesis_bounds
from brm_dyn.errors import SimulationInputError, check
from brm_dyn.fe_case import fe_system
from modal_data.rigid_body import skew
from brm_dyn.layout import Layout
from brm_dyn.thesis_case import figure11_about_b_star
from modal_data.thesis import thesis_modal_sets

E1 = np.array([1.0, 0.0, 0.0])
CHECK_ANGLES = np.linspace(0.0, 2.0 * np.pi, 37)


# ---------------------------------------------------------------- quaternions (scalar last)

def quaternion_dcm(q) -> np.ndarray:
    """C(q) (3, 3): inertial → body components (module docstring)."""
    v, s = np.asarray(q[:3], dtype=float), float(q[3])
    return (s * s - v @ v) * np.eye(3) + 2.0 * np.outer(v, v) - 2.0 * s * skew(v)


def cross(a, b) -> np.ndarray:
    """a × b for 3-vectors (np.cross costs ~50 µs a call, too much inside the ODE right side)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def quaternion_rate(q, omega) -> np.ndarray:
    """q̇ = ½ (q4 ω − ω × q_v, −ω·q_v) for the body rate ω (rad/s, body components)."""
    out = np.empty(4)
    out[:3] = 0.5 * (q[3] * omega - cross(omega, q[:3]))
    out[3] = -0.5 * (omega @ q[:3])
    return out


def error_quaternion(q_command, q) -> np.ndarray:
    """q_E with C(q_E) = C(q) C(q_c)ᵀ: the attitude q relative to the command q_c (Wie)."""
    c1, c2, c3, c4 = q_command
    W = np.array([[c4, c3, -c2, -c1], [-c3, c4, c1, -c2], [c2, -c1, c4, -c3], [c1, c2, c3, c4]])
    return W @ np.asarray(q, dtype=float)


def rotation_quaternion(rotation_vector) -> np.ndarray:
    """The quaternion of a rotation by |φ| about φ/|φ| (φ in rad)."""
    phi = np.asarray(rotation_vector, dtype=float)
    a = float(np.linalg.norm(phi))
    axis = phi / a if a > 0 else E1
    return np.concatenate([axis * np.sin(0.5 * a), [np.cos(0.5 * a)]])


def error_angle(q_error) -> np.ndarray:
    """Angle between actual and commanded attitude, 2 atan2(|q_E,v|, |q_E4|) (rad); q_error
    (..., 4). Accurate at nanoradians, unlike the thesis's arccos of q_4E."""
    q = np.asarray(q_error, dtype=float)
    return 2.0 * np.arctan2(np.linalg.norm(q[..., :3], axis=-1), np.abs(q[..., 3]))


# ---------------------------------------------------------------- plant

def _rotation_and_derivative(alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """(^ρC^t(α), d ^ρC^t/dα) of Eq 18 for one angle (scalar fast path of brm_dyn.frames)."""
    c, s = np.cos(alpha), np.sin(alpha)
    return (np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]]),
            np.array([[0.0, 0.0, 0.0], [0.0, -s, c], [0.0, -c, -s]]))


@dataclass(frozen=True)
class Plant:
    """The two flexible telescopes about B* (module docstring).

    I_tau_B (3, 3): transmitter inertia about B*, t frame (kg·m²); J_rho (3, 3): receiver
    inertia about B*, ρ frame; omega_* (n_b,): cantilever ω (rad/s); C_tau (n_τ, 3): rotation
    columns of M_τEO ({B}); C_rho (n_ρ, 3): rotation columns of M_ρEO at α = 0 (ρ = {B} there);
    receiver_coupling_rotates: C_ρ(α) = C_rho ^ρC^t(α) (FE sets) or constant (thesis)."""

    I_tau_B: np.ndarray
    J_rho: np.ndarray
    omega_tau: np.ndarray
    omega_rho: np.ndarray
    C_tau: np.ndarray
    C_rho: np.ndarray
    receiver_coupling_rotates: bool
    name: str = "plant"

    def __post_init__(self):
        for key in ("I_tau_B", "J_rho"):
            a = np.asarray(getattr(self, key), dtype=float)
            ok = a.shape == (3, 3) and np.all(np.isfinite(a)) and np.allclose(a, a.T, atol=1e-9 * np.abs(a).max())
            check(ok and np.linalg.eigvalsh(a)[0] > 0, SimulationInputError, key,
                  a.tolist() if a.size == 9 else a.shape, "a symmetric positive definite 3 × 3 (kg·m²)")
        for w, c in (("omega_tau", "C_tau"), ("omega_rho", "C_rho")):
            om, cc = np.asarray(getattr(self, w), float), np.asarray(getattr(self, c), float)
            check(om.ndim == 1 and np.all(np.isfinite(om)) and np.all(om > 0), SimulationInputError,
                  w, om.tolist(), "a 1-D array of ω > 0 (rad/s)")
            check(cc.shape == (om.size, 3) and np.all(np.isfinite(cc)), SimulationInputError,
                  f"{c} (shape)", cc.shape, f"finite ({om.size}, 3)")
        worst = min(np.linalg.eigvalsh(self.effective_inertia(a))[0] for a in CHECK_ANGLES)
        check(worst > 0, SimulationInputError, f"{self.name}: coupling (I_S − Σ CᵀC has eigenvalue "
              f"{worst:.4g} kg·m²)", f"bound ratio {self.bound_ratio():.4g}",
              "a coupling with Σ_b C_bᵀ C_b < I_S(α) at every α (bound ratio < 1)")

    @property
    def n_tau(self) -> int:
        return self.omega_tau.size

    @property
    def n_rho(self) -> int:
        return self.omega_rho.size

    def receiver_rotation(self, alpha: float) -> tuple[np.ndarray, np.ndarray]:
        """(R, dR/dα): the map of t components onto the frame the receiver coupling is fixed in."""
        if self.receiver_coupling_rotates:
            return _rotation_and_derivative(alpha)
        return np.eye(3), np.zeros((3, 3))

    def inertia(self, alpha: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(I_S(α), J_ρ(α), dJ_ρ/dα) in t components about B* (kg·m²)."""
        C, dC = _rotation_and_derivative(alpha)
        J = C.T @ self.J_rho @ C
        return self.I_tau_B + J, J, dC.T @ self.J_rho @ C + C.T @ self.J_rho @ dC

    def effective_inertia(self, alpha: float) -> np.ndarray:
        """I_S(α) − C_τᵀ C_τ − C_ρ(α)ᵀ C_ρ(α): the inertia left after the modes (kg·m²)."""
        c_rho = self.C_rho @ self.receiver_rotation(alpha)[0]
        return self.inertia(alpha)[0] - self.C_tau.T @ self.C_tau - c_rho.T @ c_rho

    def bound_ratio(self, alpha: float = 0.0) -> float:
        """λ_max(Σ CᵀC, I_S(α)) (brm_dyn.coupling.bound_ratio): < 1 is physical."""
        c = np.vstack([self.C_tau, self.C_rho @ self.receiver_rotation(alpha)[0]])
        return bound_ratio(c, self.inertia(alpha)[0])


def thesis_plant(coupling_scale: float = 1.0, layout: Layout | None = None,
                 with_coupling: bool = True) -> Plant:
    """Figure 17 single-body ω, Figure 14 M_AEO × ``coupling_scale`` for both bodies (constant
    in {B}), Figure 11 closed-form inertia in ``layout`` (default layout). Figure 14 itself
    (scale 1) has bound ratio ≈ 1e4 and is rejected; ``max_thesis_coupling_scale`` gives the
    largest physical scale."""
    check(np.isfinite(coupling_scale) and coupling_scale >= 0, SimulationInputError,
          "coupling_scale", coupling_scale, "a finite number ≥ 0")
    I_tau, J_rho = figure11_about_b_star(layout)
    sets = thesis_modal_sets()
    s = coupling_scale * float(with_coupling)
    return Plant(I_tau, J_rho, sets["transmitter"].omega_rad_s, sets["receiver"].omega_rad_s,
                 s * sets["transmitter"].M_AE, s * sets["receiver"].M_AE, False,
                 f"thesis (Figure 14 x {s:g})")


def max_thesis_coupling_scale(layout: Layout | None = None) -> float:
    """The scale s at which I_S − s² Σ CᵀC (Figure 14, α = 0) becomes singular: 1/√(the
    spacecraft bound ratio of :func:`brm_dyn.coupling.thesis_bounds`)."""
    return float(1.0 / np.sqrt(thesis_bounds(layout)["spacecraft"]))


def fe_plant(sets: dict, layout: Layout | None = None, n_modes: int | None = None) -> Plant:
    """The plant of two FE modal sets (about their attachment points A, 6 columns; see
    brm_dyn.fe_case): rotation blocks of M_ARO and rotation columns of M_AEO at α = 0."""
    system, _, _, omega = fe_system(sets, layout, [0.0], n_modes)
    return Plant(system.transmitter.M_ARO[0, 3:, 3:], system.receiver.M_ARO[0, 3:, 3:],
                 omega["transmitter"], omega["receiver"], system.transmitter.M_AEO[0, :, 3:],
                 system.receiver.M_AEO[0, :, 3:], True,
                 f"fe ({sets['transmitter'].name}, {sets['receiver'].name})")


# ---------------------------------------------------------------- command, control, state

@dataclass(frozen=True)
class CommandProfile:
    """Eq 10: ω̇_c,i(t) = a_i sin(f_i t) (rad/s², t frame) and α̈(t) = a_α sin(f_α t)."""

    rate_amplitudes: tuple = (0.308e-5, 7.896e-5, -1.097e-5)  # rad/s²
    rate_frequencies: tuple = (0.0079, 0.0126, 0.0105)  # rad/s
    gimbal_amplitude: float = 1.1484e-4  # rad/s²
    gimbal_frequency: float = 0.0209  # rad/s

    def rate_acceleration(self, t: float) -> np.ndarray:
        return np.asarray(self.rate_amplitudes) * np.sin(np.asarray(self.rate_frequencies) * t)

    def gimbal_acceleration(self, t: float) -> float:
        return self.gimbal_amplitude * np.sin(self.gimbal_frequency * t)


THESIS_PROFILE = CommandProfile()
HOLD = CommandProfile((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 0.0)


class Feedforward(enum.Enum):
    """Eq 5 open-loop torque at the commanded motion, applied through the wheels.
    NONE: PD only. TRANSMITTER: I_S ω̇_c + ω_c × (I_S ω_c + h_W) (the commanded transmitter
    slew, the gimbal reaction left to the PD). FULL: all of Eq 5, gimbal terms included."""

    NONE = "none"
    TRANSMITTER = "transmitter"
    FULL = "full"


@dataclass(frozen=True)
class Controller:
    """Eq 8 gains k (N·m) and time constants τ (s), scalar or per axis; ``compensators``: one
    tuple of SecondOrderFilter per axis (t1, t2, t3) or a single tuple used for every axis."""

    gain: object = 5000.0
    time_constant: object = 0.3
    compensators: tuple = ()
    feedforward: Feedforward = Feedforward.TRANSMITTER

    def pd_law(self) -> PDLaw:
        return PDLaw(self.gain, self.time_constant)

    def per_axis_filters(self) -> tuple:
        comp = tuple(self.compensators)
        if len(comp) == 3 and all(isinstance(c, (tuple, list)) for c in comp):
            return tuple(cascade(c) for c in comp)
        return (cascade(comp),) * 3


@dataclass(frozen=True)
class InitialState:
    """Eq 9 by default (q_τ = q_c = (0, 0, 0, 1), ω = 0, α = α̇ = 0); ``attitude_error_rad``
    is the rotation vector of the attitude relative to the command (thesis: 10 nrad)."""

    attitude_error_rad: tuple = (0.0, 0.0, 0.0)
    omega_rad_s: tuple = (0.0, 0.0, 0.0)
    alpha_rad: float = 0.0
    alpha_rate_rad_s: float = 0.0
    wheel_momentum: tuple = (0.0, 0.0, 0.0)  # N·m·s, t frame
    eta: np.ndarray | None = None  # (n_τ + n_ρ,) modal coordinates
    eta_rate: np.ndarray | None = None


@dataclass(frozen=True)
class StateLayout:
    """Slices of the state vector y: q (4), ω (3), α, α̇, h_W (3), q_c (4), ω_c (3),
    η_τ, η_ρ, η̇_τ, η̇_ρ, then the compensator states axis by axis."""

    n_tau: int
    n_rho: int
    n_filter: tuple  # states per axis

    def __post_init__(self):
        n_e = self.n_tau + self.n_rho
        edges = np.cumsum([0, 4, 3, 1, 1, 3, 4, 3, n_e, n_e, *self.n_filter])
        object.__setattr__(self, "_edges", edges)

    def _s(self, i: int) -> slice:
        return slice(int(self._edges[i]), int(self._edges[i + 1]))

    q = property(lambda self: self._s(0))
    omega = property(lambda self: self._s(1))
    alpha = property(lambda self: int(self._edges[2]))
    alpha_rate = property(lambda self: int(self._edges[3]))
    wheel = property(lambda self: self._s(4))
    q_c = property(lambda self: self._s(5))
    omega_c = property(lambda self: self._s(6))
    eta = property(lambda self: self._s(7))
    eta_rate = property(lambda self: self._s(8))

    def filter(self, axis: int) -> slice:
        return self._s(9 + axis)

    @property
    def size(self) -> int:
        return int(self._edges[-1])


@dataclass(frozen=True)
class SimulationResult:
    """Time histories: t (n_t,) s; attitude_error_rad (n_t,) angle between actual and commanded
    attitude; rate_error_rad_s (n_t, 3) commanded minus actual rate (Figures 18–20's middle
    plot); y (n_t, n_y) the full state (``layout``)."""

    t: np.ndarray
    attitude_error_rad: np.ndarray
    rate_error_rad_s: np.ndarray
    y: np.ndarray
    layout: StateLayout
    plant: Plant = field(repr=False)
    n_rhs: int = 0

    def final_attitude_error(self) -> float:
        return float(self.attitude_error_rad[-1])

    def max_rate_error(self, t_from: float = 0.0) -> float:
        """max over t ≥ t_from and the three axes of |ω_c − ω| (rad/s)."""
        return float(np.abs(self.rate_error_rad_s[self.t >= t_from]).max())

    def quaternion_norm(self) -> np.ndarray:
        return np.linalg.norm(self.y[:, self.layout.q], axis=1)

    def angular_momentum_inertial(self) -> np.ndarray:
        """(n_t, 3) total H about B* (module docstring), inertial components (N·m·s)."""
        L, p = self.layout, self.plant
        out = np.empty((self.t.size, 3))
        for i, y in enumerate(self.y):
            out[i] = quaternion_dcm(y[L.q]).T @ _momentum(p, L, y)
        return out

    def rigid_kinetic_energy(self) -> np.ndarray:
        """½ ωᵀ I_S(α) ω (J), the rigid part only."""
        L = self.layout
        return np.array([0.5 * y[L.omega] @ self.plant.inertia(y[L.alpha])[0] @ y[L.omega]
                         for y in self.y])


def _total_momentum(I_S, J, C_tau, C_rho, omega, alpha_rate, eta_rate, wheel) -> np.ndarray:
    """H = I_S ω + J_ρ α̇ t1 + C_τᵀ q̇_τ + C_ρᵀ q̇_ρ + h_W about B*, t components (N·m·s)."""
    n_t = C_tau.shape[0]
    return (I_S @ omega + J @ E1 * alpha_rate + C_tau.T @ eta_rate[:n_t] + C_rho.T @ eta_rate[n_t:]
            + wheel)


def _momentum(p: Plant, L: StateLayout, y) -> np.ndarray:
    I_S, J, _ = p.inertia(y[L.alpha])
    c_rho = p.C_rho @ p.receiver_rotation(y[L.alpha])[0]
    return _total_momentum(I_S, J, p.C_tau, c_rho, y[L.omega], y[L.alpha_rate], y[L.eta_rate], y[L.wheel])


def _initial_vector(plant: Plant, L: StateLayout, init: InitialState) -> np.ndarray:
    y = np.zeros(L.size)
    y[L.q] = rotation_quaternion(init.attitude_error_rad)
    y[L.q_c] = (0.0, 0.0, 0.0, 1.0)
    y[L.omega] = init.omega_rad_s
    y[L.alpha], y[L.alpha_rate] = init.alpha_rad, init.alpha_rate_rad_s
    y[L.wheel] = init.wheel_momentum
    n_e = plant.n_tau + plant.n_rho
    for key, sl in (("eta", L.eta), ("eta_rate", L.eta_rate)):
        v = getattr(init, key)
        if v is not None:
            v = np.asarray(v, dtype=float)
            check(v.shape == (n_e,) and np.all(np.isfinite(v)), SimulationInputError,
                  f"initial.{key} (shape)", v.shape, f"finite ({n_e},) = n_τ + n_ρ")
            y[sl] = v
    check(bool(np.all(np.isfinite(y))), SimulationInputError, "initial", init, "finite values")
    return y


def _rhs_factory(plant: Plant, controller: Controller | None, filters: tuple, profile: CommandProfile,
                 L: StateLayout):
    n_t = plant.n_tau
    w2_tau, w2_rho = plant.omega_tau**2, plant.omega_rho**2
    C_tau, Ct_rho = plant.C_tau, plant.C_rho
    if controller is not None:
        pd = controller.pd_law()
        ff = controller.feedforward

    s_q, s_w, i_a, i_ad, s_h = L.q, L.omega, L.alpha, L.alpha_rate, L.wheel
    s_qc, s_wc, s_e, s_ed = L.q_c, L.omega_c, L.eta, L.eta_rate
    s_f = [L.filter(i) for i in range(3)]

    def rhs(t, y):
        q, w, a, a_d, h = y[s_q], y[s_w], y[i_a], y[i_ad], y[s_h]
        q_c, w_c = y[s_qc], y[s_wc]
        eta, eta_d = y[s_e], y[s_ed]
        a_dd = profile.gimbal_acceleration(t)
        w_c_dot = profile.rate_acceleration(t)
        I_S, J, dJ = plant.inertia(a)
        R, dR = plant.receiver_rotation(a)
        C_rho = Ct_rho @ R
        w_rho = w + a_d * E1
        dy = np.zeros_like(y)
        h_dot = np.zeros(3)
        if controller is not None:
            e = pd.wheel_rate(error_quaternion(q_c, q), w - w_c)
            for i, f in enumerate(filters):
                xf = y[s_f[i]]
                h_dot[i] = f.C @ xf + f.D * e[i]
                dy[s_f[i]] = f.A @ xf + f.B * e[i]
            if ff is not Feedforward.NONE:
                m_ff = I_S @ w_c_dot + cross(w_c, I_S @ w_c + h)
                if ff is Feedforward.FULL:
                    m_ff += (dJ * a_d) @ (w_c + a_d * E1) + cross(w_c, J @ E1 * a_d) + J @ E1 * a_dd
                h_dot -= m_ff
        H = _total_momentum(I_S, J, C_tau, C_rho, w, a_d, eta_d, h)
        # Eq 6 right-hand side: −ḣ_W − ω × H − İ_ρ ω_ρ − J_ρ α̈ t1 − Ċ_ρᵀ q̇_ρ
        f_rho = Ct_rho.T @ eta_d[n_t:]
        torque = (-h_dot - cross(w, H) - (dJ * a_d) @ w_rho - J @ E1 * a_dd
                  - (dR * a_d).T @ f_rho)
        # receiver modal forcing without ω̇: C̃_ρ (R α̈ t1 + Ṙ ω_ρ) (Eq 7 in the coupling frame)
        g_rho = Ct_rho @ (R @ E1 * a_dd + (dR * a_d) @ w_rho)
        rhs_w = torque + C_tau.T @ (w2_tau * eta[:n_t]) + C_rho.T @ (g_rho + w2_rho * eta[n_t:])
        w_dot = np.linalg.solve(I_S - C_tau.T @ C_tau - C_rho.T @ C_rho, rhs_w)
        # Eq 23 first row for each body
        dy[s_ed] = np.concatenate([-C_tau @ w_dot - w2_tau * eta[:n_t],
                                   -C_rho @ w_dot - g_rho - w2_rho * eta[n_t:]])
        dy[s_e] = eta_d
        dy[s_q] = quaternion_rate(q, w)
        dy[s_w] = w_dot
        dy[i_a], dy[i_ad] = a_d, a_dd
        dy[s_h] = h_dot
        dy[s_qc] = quaternion_rate(q_c, w_c)
        dy[s_wc] = w_c_dot
        return dy

    return rhs


METHODS = ("DOP853", "RK45", "Radau", "LSODA", "BDF")


def simulate(plant: Plant, controller: Controller | None = None, profile: CommandProfile = THESIS_PROFILE,
             duration_s: float = 20.0, initial: InitialState = InitialState(), *, method: str = "DOP853",
             rtol: float = 1e-10, atol: float = 1e-14, n_output: int = 401) -> SimulationResult:
    """Integrate the module's equations with scipy.integrate.solve_ivp over [0, ``duration_s``]
    (s); ``controller=None`` leaves the wheels alone (ḣ_W = 0). Outputs at ``n_output``
    equally spaced times. DOP853 by default; Radau/LSODA/BDF for stiff (high-gain) cases."""
    check(np.isfinite(duration_s) and duration_s > 0, SimulationInputError, "duration_s", duration_s, "> 0 s")
    check(method in METHODS, SimulationInputError, "method", method, f"one of {METHODS}")
    check(isinstance(n_output, int) and n_output >= 2, SimulationInputError, "n_output", n_output, "an integer ≥ 2")
    check(0 < rtol < 1 and atol > 0, SimulationInputError, "rtol, atol", (rtol, atol), "0 < rtol < 1, atol > 0")
    filters = controller.per_axis_filters() if controller is not None else ()
    L = StateLayout(plant.n_tau, plant.n_rho, tuple(f.n_states for f in filters) or (0, 0, 0))
    rhs = _rhs_factory(plant, controller, filters, profile, L)
    t_eval = np.linspace(0.0, duration_s, n_output)
    sol = scipy.integrate.solve_ivp(rhs, (0.0, duration_s), _initial_vector(plant, L, initial),
                                    method=method, t_eval=t_eval, rtol=rtol, atol=atol)
    check(sol.success, SimulationInputError, "solve_ivp", sol.message,
          "a successful integration (try method='Radau' or a looser rtol)")
    y = sol.y.T
    q_e = np.array([error_quaternion(r[L.q_c], r[L.q]) for r in y])
    return SimulationResult(sol.t, error_angle(q_e), y[:, L.omega_c] - y[:, L.omega], y, L, plant, sol.nfev)
