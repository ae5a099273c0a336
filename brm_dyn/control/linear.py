"""The linear closed-loop model of the BRM spacecraft for control engineers.

Linearized about the commanded motion with the gimbal angle α frozen and the commanded rates
neglected (Eq 10 gives |ω_c| ≤ 2e-3 rad/s, so the gyroscopic terms ω_c × (I θ̇) are ~1e-3 of
the PD's over the bandwidths of interest): small rotation θ (rad, t components, the error's
rotation vector: q_E ≈ (θ/2, 1)) of the transmitter frame relative to the command, and both
bodies' modal coordinates η (unit modal mass, transmitter first). Eq 16/22 for the whole
spacecraft about B*:

    [I_S(α)  Cᵀ] [θ̈]   [0  0      ] [θ̇]   [0  0 ] [θ]   [u]
    [C       1 ] [η̈] + [0  2ζΩ    ] [η̇] + [0  Ω²] [η] = [0],    C = [C_τ; C_ρ(α)]

with u the torque on the spacecraft (N·m, t frame: the wheels' −ḣ_W plus a disturbance d) and
optional modal damping ζ (default 0, as the thesis). Sensor and actuator are collocated (both
on the rigid {B}), so θ_i/u_i has zeros interlacing its poles (``clamped_axis_frequencies``).

Control: the controller block of ``Controller.block()`` (brm_dyn.control.laws.ControlBlock, any
registered law; the built-in is Eq 8, ḣ_W,i = H_i[k_i (θ_i/2 + τ_i θ̇_i)] with compensators H_i
in series) on the linearized measurement m = (θ/2, θ̇) (q_iE q_4E ≈ θ_i/2, ω_E ≈ θ̇), the same
block the nonlinear simulation integrates. Continuous, or sampled-data: plant ZOH-discretized
at T_s (exact), the block's discrete equivalent (Controller.discretization: ZOH by default, or
Tustin; the same as the nonlinear simulation's), and an
optional loop delay 0 ≤ d ≤ T_s (the output of sample k acts from t_k + d: one extra held input).

Models are :class:`LinearModel` (A, B, C, D with state, input and output names and units);
``to_control()`` gives a python-control StateSpace (optional extra ``control``), ``save_mat``
a MATLAB/Simulink .mat. Stability: max Re λ < 0 (continuous) or max |z| < 1 (discrete);
``critical_gains`` bisects on it per axis; ``sampled_critical_gains`` finds the same gains of a
sampled loop directly, where an eigenvalue of A0 + k u c crosses the unit circle.
"""

import functools
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import scipy.io
import scipy.linalg

from brm_dyn.control.laws import PD_LAW, Controller, hold_transition
from brm_dyn.errors import ControlInputError, check
from brm_dyn.plant import Plant
from brm_kernel.atomic import replace_file

AXES = ("t1", "t2", "t3")
# |z| − 1 or Re λ up to this counts as marginal, not unstable: a mode the loop cannot see (zero
# coupling) keeps its undamped poles on the stability boundary at every gain
MARGINAL = 1e-9
# the gain the other axes keep while one axis's critical gain is searched (N·m; stable for every
# sample period of interest here, T_s ≤ 0.1 s with the Figure 11 inertias)
REFERENCE_GAIN = 1.0e5


@dataclass(frozen=True)
class LinearModel:
    """x' = A x + B u, y = C x + D u (x' = ẋ continuous, x_{k+1} discrete of period
    ``sample_period_s``); ``states``, ``inputs``, ``outputs`` name each row/column with its unit."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple
    inputs: tuple
    outputs: tuple
    sample_period_s: float | None = None

    @property
    def is_discrete(self) -> bool:
        return self.sample_period_s is not None

    def poles(self) -> np.ndarray:
        """Eigenvalues of A (1/s continuous, z discrete)."""
        return np.linalg.eigvals(self.A)

    def stability_measure(self) -> float:
        """max Re λ (1/s) for a continuous model, max |z| − 1 for a discrete one: > 0 unstable."""
        p = self.poles()
        return float(np.max(np.abs(p)) - 1.0) if self.is_discrete else float(np.max(p.real))

    def step_response(self, t, x0=None, u=None) -> np.ndarray:
        """Outputs (n_t, n_y) at the times t (s, continuous models) for a constant input u
        from t = 0 and initial state x0 (exact, by the matrix exponential of [[A, B], [0, 0]])."""
        check(not self.is_discrete, ControlInputError, "model", "discrete", "a continuous model")
        n, m = self.A.shape[0], self.B.shape[1]
        x0 = np.zeros(n) if x0 is None else np.asarray(x0, float)
        u = np.zeros(m) if u is None else np.asarray(u, float)
        out = []
        for ti in np.atleast_1d(t):
            phi, gamma = hold_transition(self.A, self.B, ti)
            out.append(self.C @ (phi @ x0 + gamma @ u) + self.D @ u)
        return np.array(out)

    def to_control(self):
        """The python-control StateSpace (``pip install brm[control]``), names kept."""
        try:
            import control
        except ImportError as exc:  # optional extra
            raise ImportError("python-control is not installed; pip install -e '.[control]'") from exc
        return control.ss(self.A, self.B, self.C, self.D, 0 if self.sample_period_s is None else self.sample_period_s,
                          states=list(self.states), inputs=list(self.inputs), outputs=list(self.outputs))

    def save_mat(self, path) -> Path:
        """Write A, B, C, D, Ts (0 continuous) and the state/input/output names (cell arrays)
        to a MATLAB .mat file (for Simulink's State-Space block), replaced whole or not at all."""
        data = {"A": self.A, "B": self.B, "C": self.C, "D": self.D,
                "Ts": 0.0 if self.sample_period_s is None else float(self.sample_period_s),
                **{k: np.array(getattr(self, k), dtype=object) for k in ("states", "inputs", "outputs")}}
        replace_file(path, writer=lambda tmp: scipy.io.savemat(tmp, data))
        return Path(path)


def _second_order(plant: Plant, alpha: float, zeta) -> tuple:
    """(M, Dmp, K, C) of the module docstring at α (rad), ζ scalar or per mode."""
    I_S = plant.inertia(alpha)[0]
    C = np.vstack([plant.C_tau, plant.C_rho @ plant.receiver_rotation(alpha)[0]])
    omega = np.concatenate([plant.omega_tau, plant.omega_rho])
    z = plant.modal_damping(zeta)
    n = 3 + omega.size
    M = np.eye(n)
    M[:3, :3], M[:3, 3:], M[3:, :3] = I_S, C.T, C
    K = np.diag(np.concatenate([np.zeros(3), omega**2]))
    Dmp = np.diag(np.concatenate([np.zeros(3), 2.0 * z * omega]))
    return M, Dmp, K, C


def _mode_names(plant: Plant) -> list:
    return [f"eta_tau{i + 1}" for i in range(plant.n_tau)] + [f"eta_rho{i + 1}" for i in range(plant.n_rho)]


def plant_model(plant: Plant, alpha: float = 0.0, zeta=0.0) -> LinearModel:
    """Open loop: inputs u_t1..t3 (torque on the spacecraft, N·m), outputs θ (rad) and θ̇
    (rad/s) per axis; states θ, η, θ̇, η̇ (module docstring)."""
    M, Dmp, K, _ = _second_order(plant, alpha, zeta)
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ Dmp]])
    B = np.vstack([np.zeros((n, 3)), Minv[:, :3]])
    C = np.zeros((6, 2 * n))
    C[:3, :3], C[3:, n:n + 3] = np.eye(3), np.eye(3)
    modes = _mode_names(plant)
    states = ([f"theta_{a} (rad)" for a in AXES] + [f"{m} (kg^0.5 m)" for m in modes]
              + [f"omega_{a} (rad/s)" for a in AXES] + [f"{m}_rate (kg^0.5 m/s)" for m in modes])
    return LinearModel(A, B, C, np.zeros((6, 3)), tuple(states), tuple(f"u_{a} (N m)" for a in AXES),
                       tuple([f"theta_{a} (rad)" for a in AXES] + [f"omega_{a} (rad/s)" for a in AXES]))


def _zoh_pair(A, B, T: float, d: float) -> tuple:
    """(Φ, Γ0, Γ1) with x_{k+1} = Φ x_k + Γ0 u_k + Γ1 u_{k−1} for an input u_k held on
    [t_k + d, t_{k+1} + d), 0 ≤ d ≤ T (Franklin–Powell's fractional delay)."""
    Phi, _ = hold_transition(A, B, T)
    Phi_a, G_a = hold_transition(A, B, T - d)  # from t_k + d to t_{k+1}, input u_k
    _, G_d = hold_transition(A, B, d)  # from t_k to t_k + d, input u_{k−1}
    return Phi, G_a, Phi_a @ G_d


@functools.lru_cache(maxsize=64)
def _discrete_plant(plant: Plant, alpha: float, zeta, T: float, d: float) -> tuple:
    """(plant_model, Φ, Γ0, Γ1): the ZOH discretization depends on the plant and T_s, not the gains."""
    P = plant_model(plant, alpha, zeta)
    return (P, *_zoh_pair(P.A, P.B, T, d))


def _measurement_rows(P: LinearModel) -> np.ndarray:
    """(6, n_x) the linearized controller measurement m = (θ/2, θ̇) (brm_dyn.control.laws.MEASUREMENT:
    q_iE q_4E ≈ θ_i/2, ω_iE ≈ θ̇_i) from plant_model's outputs (θ, θ̇)."""
    return np.vstack([0.5 * P.C[:3], P.C[3:]])


def closed_loop(plant: Plant, controller: Controller, alpha: float = 0.0, zeta=0.0) -> LinearModel:
    """The closed loop of ``plant`` under ``controller`` (``Controller.block()``: any registered
    law with the compensators in series; the feedforward does not enter a linear model about the
    command). Inputs d_t1..t3 (disturbance torque, N·m); outputs θ (rad), θ̇ (rad/s), ḣ_W (N·m). Continuous if the controller is, else
    discrete at its sample period with its loop delay (≤ T_s)."""
    T = controller.sample_period_s
    zeta_key = tuple(np.atleast_1d(np.asarray(zeta, float)).tolist())
    if T is None:
        P = plant_model(plant, alpha, zeta)
    else:
        P, Phi, G0, G1 = _discrete_plant(plant, float(alpha), zeta_key if len(zeta_key) > 1 else zeta_key[0], float(T),
                                         float(controller.loop_delay_s))
        check(controller.loop_delay_s <= T, ControlInputError, "loop_delay_s", controller.loop_delay_s,
              f"[0, sample_period_s = {T}] s in the linear model")
    block = controller.block()
    n_p = P.A.shape[0]
    E = block.W @ _measurement_rows(P)  # e = E x_p, the block's blended measurement
    n_f = block.n_states
    # ḣ_W = C x_f + D e;  x_f' = A x_f + B e;  u = −ḣ_W + d
    H_x = np.hstack([block.D @ E, block.C])  # ḣ_W = H_x [x_p; x_f]
    filt_rows = np.hstack([block.B @ E, block.A])
    filter_states = list(block.states)
    outputs = tuple(list(P.outputs) + [f"hdot_W_{a} (N m)" for a in AXES])
    C_out = np.vstack([np.hstack([P.C, np.zeros((6, n_f))]), H_x])
    if T is None:
        A = np.vstack([np.hstack([P.A, np.zeros((n_p, n_f))]), filt_rows])
        A[:n_p] -= P.B @ H_x
        B = np.vstack([P.B, np.zeros((n_f, 3))])
        return LinearModel(A, B, C_out, np.zeros((9, 3)), P.states + tuple(filter_states),
                           tuple(f"d_{a} (N m)" for a in AXES), outputs)
    # state (x_p, x_f, u_{k−1}); u_k = −H_x [x_p; x_f] + d_k
    n = n_p + n_f
    A = np.zeros((n + 3, n + 3))
    A[:n_p, :n_p] = Phi
    A[:n_p, :n] -= G0 @ H_x
    A[:n_p, n:] = G1
    A[n_p:n, :n] = filt_rows
    A[n:, :n] = -H_x
    B = np.vstack([G0, np.zeros((n_f, 3)), np.eye(3)])
    C_out = np.hstack([C_out, np.zeros((9, 3))])
    states = P.states + tuple(filter_states) + tuple(f"u_prev_{a} (N m)" for a in AXES)
    return LinearModel(A, B, C_out, np.zeros((9, 3)), states, tuple(f"d_{a} (N m)" for a in AXES), outputs, T)


def rk4_step_model(model: LinearModel, step_s: float) -> LinearModel:
    """One step h of classical fixed-step Runge–Kutta (a Simulink ode4 run) on a continuous
    closed loop, as a discrete model: A_h = Σ_{j≤4} (h A)^j / j!, B_h = h Σ_{j≤4} (h A)^{j−1} B / j!
    (input held over the step)."""
    check(not model.is_discrete, ControlInputError, "model", "discrete", "a continuous model")
    hA = step_s * model.A
    term, A_h, S = np.eye(hA.shape[0]), np.eye(hA.shape[0]), np.eye(hA.shape[0])
    for j in range(1, 5):
        term = term @ hA / j
        A_h = A_h + term
        if j < 4:
            S = S + term / (j + 1)
    return LinearModel(A_h, step_s * S @ model.B, model.C, model.D, model.states, model.inputs, model.outputs, step_s)


def _with_axis_gain(controller: Controller, axis: int, gain: float, other_gain: float) -> Controller:
    g = np.full(3, other_gain, dtype=float)
    g[axis] = gain
    return replace(controller, gain=g)


def critical_gains(plant: Plant, controller: Controller, alpha: float = 0.0, zeta=0.0, *, k_low: float = 1e3,
                   k_high: float = 1e11, other_gain: float = REFERENCE_GAIN, rtol: float = 1e-6,
                   integrator_step_s: float | None = None, axes=(0, 1, 2), n_scan: int = 60) -> np.ndarray:
    """(3,) the lowest gain k_i (N·m) on axis i, the other axes at ``other_gain``, where the
    closed loop (``closed_loop``; with ``integrator_step_s`` h its RK4 step model instead, the
    fixed-step-integrator hypothesis) loses stability: a log scan of [k_low, k_high] (60 points)
    brackets the first loss of stability above the lowest stable scanned gain (a lag filter can
    make the lowest gains unstable), bisection refines it to ``rtol``; inf where the loop stays
    stable up to k_high (a continuous collocated PD); nan where no scanned gain is stable and
    for axes not in ``axes``."""
    out = np.full(3, np.nan)
    grid = np.geomspace(k_low, k_high, n_scan)
    for axis in axes:
        out[axis] = np.inf
        def measure(kk):
            model = closed_loop(plant, _with_axis_gain(controller, axis, kk, other_gain), alpha, zeta)
            return (model if integrator_step_s is None else rk4_step_model(model, integrator_step_s)).stability_measure()
        values = np.array([measure(kk) for kk in grid])
        stable = np.nonzero(values <= MARGINAL)[0]
        if stable.size == 0:
            out[axis] = np.nan
            continue
        unstable = [i for i in range(stable[0], grid.size) if values[i] > MARGINAL]
        if not unstable:
            continue
        lo, hi = grid[unstable[0] - 1], grid[unstable[0]]
        while hi / lo - 1.0 > rtol:
            mid = math.sqrt(lo * hi)
            lo, hi = (mid, hi) if measure(mid) <= MARGINAL else (lo, mid)
        out[axis] = math.sqrt(lo * hi)
    return out


def gain_linear_loop(plant: Plant, controller: Controller, alpha: float = 0.0, zeta=0.0, *,
                     other_gain: float = REFERENCE_GAIN, axes=(0, 1, 2)) -> dict:
    """{axis: (A0, u, c)}: ``closed_loop``'s A at gain k on ``axis``, the other axes at
    ``other_gain``, is A0 + k u c (u a column, c a row). The gain enters through the axis's law
    output only, so the change is rank one (checked: ControlInputError for a law whose
    states depend on its gain). From ``closed_loop`` at every axis at ``other_gain`` and at
    2 ``other_gain`` on one axis (large gains: the difference keeps its digits)."""
    k1 = float(other_gain)
    A1 = closed_loop(plant, _with_axis_gain(controller, 0, k1, k1), alpha, zeta).A
    out = {}
    for axis in axes:
        D = (closed_loop(plant, _with_axis_gain(controller, axis, 2.0 * k1, k1), alpha, zeta).A - A1) / k1
        U, s, Vt = np.linalg.svd(D)
        check(s[1] <= 1e-9 * s[0], ControlInputError, "controller.law", controller.law,
              f"a law linear in its gain (the loop's change with k_{AXES[axis]} has singular values "
              f"{s[0]:.3g}, {s[1]:.3g}: not rank one)")
        out[axis] = (A1 - k1 * D, U[:, :1] * s[0], Vt[:1])
    return out


def unit_circle_gains(A0: np.ndarray, u: np.ndarray, c: np.ndarray, *, tol: float = 1e-6) -> tuple:
    """(k, z): the gains k > 0 (ascending) at which the discrete loop A0 + k u c has an eigenvalue
    z on the unit circle, and those z. With L(z) = c (zI − A0)⁻¹ u, z is an eigenvalue iff
    k L(z) = 1; on |z| = 1, L(1/z) = conj L(z), so the crossings are the zeros of L(z) − L(1/z)
    with k = 1 / L(z) real. Those zeros are the finite eigenvalues of one (2n + 1) pencil (the
    system matrix of L(z) − L(1/z), the second term realized by (I − zA0) w = z u s):

        [zI − A0   0        −u ] [x]
        [0         I − zA0  −zu] [w] = 0
        [c         −c        0 ] [s]

    Kept: eigenvalues within ``tol`` of the unit circle whose L is real to ``tol`` (modes the
    axis cannot see, and z = 1 where L has its pole, give none); k = 1 / Re L(z/|z|), to the
    pencil's accuracy (:func:`refined_crossing_gain` refines one)."""
    n = A0.shape[0]
    I, Z = np.eye(n), np.zeros((n, n))
    u = u.reshape(n, 1)
    c = c.reshape(1, n)
    P0 = np.block([[-A0, Z, -u], [Z, I, np.zeros((n, 1))], [c, -c, np.zeros((1, 1))]])
    P1 = np.block([[I, Z, np.zeros((n, 1))], [Z, -A0, -u], [np.zeros((1, 2 * n + 1))]])
    z = scipy.linalg.eigvals(P0, -P1, check_finite=False)
    z = z[np.isfinite(z) & (np.abs(np.abs(z) - 1.0) < tol) & (z.imag >= -tol)]
    gains, on_circle = [], []
    for zz in z / np.abs(z):
        try:
            L = (c @ np.linalg.solve(zz * I - A0, u))[0, 0]
        except np.linalg.LinAlgError:  # z is a pole of L (the axis's rigid z = 1): k = 0
            continue
        if np.isfinite(L) and abs(L.imag) <= tol * abs(L) and L.real > 0:
            gains.append(1.0 / L.real)
            on_circle.append(zz)
    gains, first = np.unique(np.array(gains, float), return_index=True)
    return gains, np.array(on_circle, complex)[first]


def refined_crossing_gain(A0: np.ndarray, u: np.ndarray, c: np.ndarray, z: complex, *, iterations: int = 6) -> float:
    """The crossing gain k = 1 / L(e^{jθ}) of :func:`unit_circle_gains` from its z, θ refined by
    Newton on Im L(e^{jθ}) = 0 (L and dL/dθ = −j z c (zI − A0)⁻² u by one LU of zI − A0): the
    pencil's eigenvalue carries the conditioning of a (2n + 1) pencil, the LU solves that of
    zI − A0 only."""
    n = A0.shape[0]
    u, c = u.reshape(n, 1), c.reshape(1, n)
    theta = float(np.angle(z))
    for _ in range(iterations):
        zz = np.exp(1j * theta)
        lu = scipy.linalg.lu_factor(zz * np.eye(n) - A0, check_finite=False)
        x = scipy.linalg.lu_solve(lu, u, check_finite=False)
        L, dL = (c @ x)[0, 0], -1j * zz * (c @ scipy.linalg.lu_solve(lu, x, check_finite=False))[0, 0]
        if dL.imag == 0.0:
            break
        step = L.imag / dL.imag
        theta -= step
        if abs(step) <= 1e-15:
            break
    zz = np.exp(1j * theta)
    return float(1.0 / (c @ np.linalg.solve(zz * np.eye(n) - A0, u))[0, 0].real)


def sampled_critical_gains(plant: Plant, controller: Controller, alpha: float = 0.0, zeta=0.0, *,
                           k_low: float = 1e3, k_high: float = 1e11, other_gain: float = REFERENCE_GAIN,
                           axes=(0, 1, 2)) -> np.ndarray:
    """(3,) :func:`critical_gains` of a sampled-data loop without its scan and bisection: the
    gains where a closed-loop eigenvalue crosses the unit circle (:func:`unit_circle_gains` on
    :func:`gain_linear_loop`) split [k_low, k_high] into intervals of one stability each,
    decided by the eigenvalues at each interval's geometric middle; k_i is the upper end of the
    first stable interval (:func:`refined_crossing_gain`; inf: it reaches k_high; nan: none is
    stable, and for axes not in ``axes``). The crossing itself, where the bisection stops at its
    rtol above the MARGINAL stability measure."""
    check(controller.sample_period_s is not None, ControlInputError, "controller.sample_period_s", None,
          "a sample period (s): sampled_critical_gains takes the sampled-data loop")
    out = np.full(3, np.nan)
    for axis, (A0, u, c) in gain_linear_loop(plant, controller, alpha, zeta, other_gain=other_gain,
                                             axes=axes).items():
        k, z = unit_circle_gains(A0, u, c)
        inside = (k > k_low) & (k < k_high)
        k, z = k[inside], z[inside]
        edges = np.concatenate([[k_low], k, [k_high]])
        stable_seen = False
        for i, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
            rho = np.max(np.abs(np.linalg.eigvals(A0 + math.sqrt(lo * hi) * (u @ c)))) - 1.0
            if rho <= MARGINAL:
                stable_seen = True
            elif stable_seen:
                out[axis] = refined_crossing_gain(A0, u, c, z[i - 1])
                break
        else:
            out[axis] = np.inf if stable_seen else np.nan
    return out


def rate_loop_threshold(plant: Plant, controller: Controller, axis: int = 0, alpha: float = 0.0, zeta=0.0, *,
                        k_low: float = 1e6, k_high: float = 1e10, other_gain: float = REFERENCE_GAIN,
                        rtol: float = 1e-7) -> float:
    """The lowest gain k_i (N·m) on ``axis``, the other axes at ``other_gain``, at which one more
    closed-loop root leaves the stability region than at ``k_low``: for a loop unstable at every
    gain (Figure 19's NMP notches keep slow roots outside), where the fast sampled rate loop goes
    unstable, i.e. :func:`critical_gains`'s threshold with those slow roots set aside. Bisected
    to ``rtol``; inf if the count does not rise up to ``k_high``."""
    def count(kk):
        model = closed_loop(plant, _with_axis_gain(controller, axis, kk, other_gain), alpha, zeta)
        lam = np.linalg.eigvals(model.A)
        return int(np.sum((np.abs(lam) - 1.0 if model.is_discrete else lam.real) > MARGINAL))
    base = count(k_low)
    if count(k_high) == base:
        return math.inf
    lo, hi = k_low, k_high
    while hi / lo - 1.0 > rtol:
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if count(mid) == base else (lo, mid)
    return hi


def rigid_body_crossover(plant: Plant, controller: Controller, alpha: float = 0.0) -> np.ndarray:
    """(3,) the control bandwidth per axis (rad/s): the gain crossover |L_i(jω)| = 1 of the Eq 8
    PD on the rigid spacecraft, L_i(s) = k_i (1/2 + τ_i s) / (I_ii s²) with I_ii the axis's
    inertia I_S(α) about B* (kg·m²; the modes and the sample-and-hold left out, the definition
    of the loop's bandwidth a design starts from):

        ω_c² = (k² τ² + √(k⁴ τ⁴ + k² I_ii²)) / (2 I_ii²)

    The built-in PD law without compensators only (ControlInputError otherwise)."""
    check(controller.law == PD_LAW and not controller.compensators, ControlInputError, "controller",
          f"law {controller.law!r}, compensators {controller.compensators!r}",
          "the built-in Eq 8 PD without compensators (its rigid-body crossover has this closed form)")
    k = np.broadcast_to(np.asarray(controller.gain, float), (3,))
    tau = np.broadcast_to(np.asarray(controller.time_constant, float), (3,))
    inertia = np.diag(plant.inertia(alpha)[0])
    kt2 = (k * tau) ** 2
    return np.sqrt((kt2 + np.sqrt(kt2 ** 2 + (k * inertia) ** 2)) / (2.0 * inertia ** 2))


def clamped_axis_frequencies(plant: Plant, axis: int, alpha: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(poles, zeros) in rad/s, ascending, of the collocated θ_i/u_i (undamped): the free-free
    frequencies of the spacecraft (rigid zeros dropped) and those with θ_i held at zero (the
    transfer zeros), from the generalized eigenproblems of (K, M) and of M, K with row and
    column ``axis`` removed. Cauchy interlacing for the constraint gives z_1 ≤ p_1 ≤ z_2 ≤ …"""
    M, _, K, _ = _second_order(plant, alpha, 0.0)
    keep = [i for i in range(M.shape[0]) if i != axis]
    free = scipy.linalg.eigh(K, M, eigvals_only=True)
    held = scipy.linalg.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)
    return np.sqrt(np.clip(free[3:], 0, None)), np.sqrt(np.clip(held[2:], 0, None))


@dataclass(frozen=True)
class LoopCrossing:
    """One crossing of the axis-i loop L_i(jω) broken at the plant input: gain crossover
    (|L| = 1, phase margin φ_m = 180° + ∠L, deg) or phase crossover (∠L = −180° mod 360°,
    gain margin 1/|L|)."""

    kind: str  # "gain" or "phase"
    omega_rad_s: float
    margin: float


def loop_transfer(plant: Plant, controller: Controller, axis: int, omega_rad_s, alpha: float = 0.0,
                  zeta=0.0) -> np.ndarray:
    """L_i(jω) of the continuous loop broken at plant input i with the other two axes closed:
    with G(s) = K(s) P(s) (u → ḣ_W; K the PD and compensators, P θ, θ̇ from u),
    L_i = G_ii − G_io (1 + G_oo)⁻¹ G_oi; the loop is closed by u_i = −ḣ_W,i."""
    M, Dmp, K, _ = _second_order(plant, alpha, zeta)
    check(controller.sample_period_s is None, ControlInputError, "controller.sample_period_s",
          controller.sample_period_s, "None (loop_transfer takes the continuous loop)")
    block = controller.block()
    rhs = np.zeros((M.shape[0], 3))
    rhs[:3] = np.eye(3)
    o = [j for j in range(3) if j != axis]
    out = []
    for om in np.atleast_1d(np.asarray(omega_rad_s, float)):
        s = 1j * om
        theta = np.linalg.solve(M * s * s + Dmp * s + K, rhs)[:3]  # θ from u (3 × 3)
        G = block.transfer(s) @ np.vstack([0.5 * theta, s * theta])  # ḣ_W from u, through m = (θ/2, θ̇)
        out.append(G[axis, axis] - G[axis, o] @ np.linalg.solve(np.eye(2) + G[np.ix_(o, o)], G[o, axis]))
    return np.array(out)


def loop_model(plant: Plant, controller: Controller, axis: int, alpha: float = 0.0, zeta=0.0) -> LinearModel:
    """The loop L_i of ``loop_transfer`` as a state-space model (one input v_i, N·m; one output
    ḣ_W,i, N·m): the plant (θ, θ̇ from u) and the controller block (``Controller.block()``: the
    law and the compensators in series), G = K P (u → ḣ_W), the two other axes closed (u_o = −ḣ_W,o), axis i open (u_i = v_i). Closing it with
    v_i = −ḣ_W,i gives ``closed_loop``; ``to_control()`` hands it to python-control's
    ``stability_margins`` (continuous controllers only)."""
    check(controller.sample_period_s is None, ControlInputError, "controller.sample_period_s",
          controller.sample_period_s, "None (loop_model takes the continuous loop)")
    check(axis in (0, 1, 2), ControlInputError, "axis", axis, "0, 1 or 2 (t1, t2, t3)")
    P = plant_model(plant, alpha, zeta)
    block = controller.block()
    E = block.W @ _measurement_rows(P)  # e = E x_p, as closed_loop
    n_p, n_f = P.A.shape[0], block.n_states
    A = np.block([[P.A, np.zeros((n_p, n_f))], [block.B @ E, block.A]])
    B = np.vstack([P.B, np.zeros((n_f, 3))])
    C = np.hstack([block.D @ E, block.C])  # ḣ_W
    others = np.ones(3)
    others[axis] = 0.0
    A = A - B @ np.diag(others) @ C
    names = P.states + tuple(block.states)
    return LinearModel(A, B[:, [axis]], C[[axis]], np.zeros((1, 1)), names, (f"v_{AXES[axis]} (N m)",),
                       (f"hdot_W_{AXES[axis]} (N m)",))


def loop_crossings(plant: Plant, controller: Controller, axis: int, alpha: float = 0.0, zeta=0.0,
                   omega_rad_s=None) -> list:
    """All gain crossovers (|L_i| = 1, with the phase margin) and phase crossovers (∠L_i = −180°
    mod 360°, with the gain margin 1/|L_i|) of ``loop_transfer`` on the grid ``omega_rad_s``
    (default 1e-3…1e4 rad/s, 20 000 log points), gain crossovers refined by bisection; the
    180° phase flips at undamped poles and zeros are not phase crossovers. With
    undamped modes |L_i| is unbounded at every mode the axis sees, so there is a crossover on
    both sides of each: the list is the honest answer (python-control's ``margin`` returns one
    meaningless number here), and the eigenvalue gain margin (``critical_gains``) is the one
    number to trust for the sampled loop."""
    check(controller.sample_period_s is None, ControlInputError, "controller.sample_period_s",
          controller.sample_period_s, "None (loop_crossings takes the continuous loop)")
    w = np.geomspace(1e-3, 1e4, 20000) if omega_rad_s is None else np.asarray(omega_rad_s, float)
    Lw = loop_transfer(plant, controller, axis, w, alpha, zeta)
    mag, ph = np.abs(Lw), np.unwrap(np.angle(Lw))
    out = []
    for i in np.nonzero(np.diff(np.sign(mag - 1.0)))[0]:
        lo, hi = w[i], w[i + 1]
        for _ in range(50):
            mid = math.sqrt(lo * hi)
            above = abs(loop_transfer(plant, controller, axis, mid, alpha, zeta)[0]) > 1.0
            lo, hi = (mid, hi) if above == (mag[i] > 1.0) else (lo, mid)
        phase = np.angle(loop_transfer(plant, controller, axis, lo, alpha, zeta)[0])
        out.append(LoopCrossing("gain", float(lo), float(180.0 + math.degrees(phase))))
    turns = np.floor((ph + np.pi) / (2.0 * np.pi))
    # an undamped pole or zero flips the phase by 180° between two grid points: a sign change
    # through |L| = ∞ or 0, not a crossing of the negative real axis (its "margin" is the grid's)
    flips = np.abs(np.diff(ph)) > 0.5 * np.pi
    for i in np.nonzero((np.diff(turns) != 0) & ~flips)[0]:
        out.append(LoopCrossing("phase", float(w[i]), float(1.0 / mag[i])))
    return sorted(out, key=lambda c: c.omega_rad_s)
