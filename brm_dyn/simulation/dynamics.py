"""The equations of motion as one right-hand side y' = f(t, y): thesis Eq 1–10, 22–23.

Rotation-only model about B* (the Eq 24 "3 rigid DOF" variant; B* is held fixed, so the
angular momentum about B* is conserved exactly — a force at B* has no moment about it):

    H = I_S(α) ω + J_ρ(α) α̇ t1 + C_τᵀ η̇_τ + C_ρ(α)ᵀ η̇_ρ + h_W          (Eq 2–3 + modal part)
    dH/dt|_t + ω × H = 0   (no external torque; the wheel and gimbal torques are internal)

(brm_dyn.plant for I_S, J_ρ, C_b). Expanding the derivative gives Eq 6 (with −ḣ_W as M_C) plus
the flexibility feedback torque T_flex = −(C_τᵀ η̈_τ + C_ρᵀ η̈_ρ), i.e. Eq 23's T_reaction
without its M_ARO Ü term (that is I_S ω̇, already on the left of Eq 6). Eq 22/23's modal rows:

    η̈_τ = −C_τ ω̇ − 2ζ_τω_τ η̇_τ − ω_τ² η_τ,   η̈_ρ = −C̃_ρ d/dt(R ω_ρ) − 2ζ_ρω_ρ η̇_ρ − ω_ρ² η_ρ,
    ω_ρ = ω + α̇ t1   (Eq 7; modal damping ζ per mode, 0 as in the thesis unless given)

with C_ρ = C̃_ρ R, R = ^ρC^t(α) (FE sets) or 1 (thesis set). The algebraic loop of Eq 22 (Ü
needs η̈, η̈ needs Ü) is solved exactly: (I_S − Σ C_bᵀ C_b) ω̇ = …

Gimbal: α̈(t) prescribed (Eq 10). Command: ω̇_c(t) from Eq 10, q_c and ω_c integrated with the
same kinematics (brm_dyn.simulation.quaternion). Control: ḣ_W = K[m] − M_ff, with K the
controller as one LTI block (brm_dyn.control.laws.ControlBlock: e = W m, ẋ_K = A x_K + B e,
K[m] = C x_K + D e; for the built-in law Eq 8's PD with the Eq 19 compensators in series) on
the attitude-error measurement m = (q_iE q_4E, ω_iE = ω_i − ω_c,i) (``attitude_measurement``),
and the optional Eq 5 feedforward M_ff, a separate term (brm_dyn.control.laws.Feedforward); or,
for a sampled controller, a held ḣ_W supplied from outside. The wheels torque the spacecraft
by −ḣ_W, so the total H above is conserved even with control.

``derivative`` is written in the subset of numpy that numba compiles, its small products as
the loops below (numba's BLAS calls cost ~1 µs each at 3 × 3); brm_dyn.simulation.compiled
compiles it and holds the integrators that call it (numba is a dependency; the plain function is
the reference the tests compare against); this module imports no numba. The state layout is
brm_dyn.simulation.state's: the rigid slots at the offsets Q … OMEGA_C derived from RIGID_SLOTS,
then η, η̇ and the controller block's states.
"""


import numpy as np

from brm_dyn.control.laws import MEASUREMENT, Feedforward
from brm_dyn.simulation.state import ALPHA, ALPHA_RATE, N_RIGID, OMEGA, OMEGA_C, Q, Q_C, WHEEL

CONTROL_OFF, CONTROL_CONTINUOUS, CONTROL_HELD = 0, 1, 2
N_MEASUREMENT = len(MEASUREMENT)
_FF_NONE, _FF_FULL = Feedforward.NONE.code, Feedforward.FULL.code


def _mv(A, x):
    """A x for A (m, n), x (n,)."""
    m, n = A.shape
    out = np.zeros(m)
    for i in range(m):
        acc = 0.0
        for j in range(n):
            acc += A[i, j] * x[j]
        out[i] = acc
    return out


def _mtv(A, x):
    """Aᵀ x for A (m, n), x (m,)."""
    m, n = A.shape
    out = np.zeros(n)
    for i in range(m):
        xi = x[i]
        for j in range(n):
            out[j] += A[i, j] * xi
    return out


def _mm(A, B):
    """A B for A (m, k), B (k, n)."""
    m, k = A.shape
    n = B.shape[1]
    out = np.zeros((m, n))
    for i in range(m):
        for p in range(k):
            a = A[i, p]
            for j in range(n):
                out[i, j] += a * B[p, j]
    return out


def _put(dst, start, src):
    """dst[start:start + n] = src (n = len(src)) as a loop: numba compiles a slice assignment with
    the formatting of its shape-mismatch message, seconds of a first run's compile (docs/MEASUREMENTS.md)."""
    for i in range(src.shape[0]):
        dst[start + i] = src[i]


def _solve3(M, b):
    """M⁻¹ b for a 3 × 3 M by its adjugate (here the effective inertia, symmetric positive definite)."""
    c00 = M[1, 1] * M[2, 2] - M[1, 2] * M[2, 1]
    c01 = M[1, 2] * M[2, 0] - M[1, 0] * M[2, 2]
    c02 = M[1, 0] * M[2, 1] - M[1, 1] * M[2, 0]
    det = M[0, 0] * c00 + M[0, 1] * c01 + M[0, 2] * c02
    out = np.empty(3)
    out[0] = (c00 * b[0] + (M[0, 2] * M[2, 1] - M[0, 1] * M[2, 2]) * b[1]
              + (M[0, 1] * M[1, 2] - M[0, 2] * M[1, 1]) * b[2]) / det
    out[1] = (c01 * b[0] + (M[0, 0] * M[2, 2] - M[0, 2] * M[2, 0]) * b[1]
              + (M[0, 2] * M[1, 0] - M[0, 0] * M[1, 2]) * b[2]) / det
    out[2] = (c02 * b[0] + (M[0, 1] * M[2, 0] - M[0, 0] * M[2, 1]) * b[1]
              + (M[0, 0] * M[1, 1] - M[0, 1] * M[1, 0]) * b[2]) / det
    return out

def _cross(a, b):
    """a × b for 3-vectors."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _quaternion_rate(q, w):
    """q̇ = ½ (q4 ω − ω × q_v, −ω·q_v) of the scalar-last q (4,) at the body rate ω (3,) rad/s."""
    out = np.empty(4)
    _put(out, 0, 0.5 * (q[3] * w - _cross(w, q[:3])))
    out[3] = -0.5 * (w[0] * q[0] + w[1] * q[1] + w[2] * q[2])
    return out


def attitude_measurement(y):
    """m (N_MEASUREMENT,): what the controller block sees (brm_dyn.control.laws.MEASUREMENT):
    q_iE q_4E (i = 1..3; q_E the attitude relative to the command, as
    brm_dyn.simulation.quaternion.error_quaternion) and ω_iE = ω_i − ω_c,i (rad/s), t frame."""
    q1, q2, q3, q4 = y[Q], y[Q + 1], y[Q + 2], y[Q + 3]
    c1, c2, c3, c4 = y[Q_C], y[Q_C + 1], y[Q_C + 2], y[Q_C + 3]
    e1 = c4 * q1 + c3 * q2 - c2 * q3 - c1 * q4
    e2 = -c3 * q1 + c4 * q2 + c1 * q3 - c2 * q4
    e3 = c2 * q1 - c1 * q2 + c4 * q3 - c3 * q4
    e4 = c1 * q1 + c2 * q2 + c3 * q3 + c4 * q4
    m = np.empty(N_MEASUREMENT)
    m[0], m[1], m[2] = e1 * e4, e2 * e4, e3 * e4
    _put(m, 3, y[OMEGA:OMEGA + 3] - y[OMEGA_C:OMEGA_C + 3])
    return m


def angular_momentum(I_S, w, J1, alpha_rate, C_tau, C_rho, eta_rate, h):
    """H about B* (module docstring), t components (N·m·s): I_S ω + J_ρ t1 α̇ + C_τᵀ η̇_τ +
    C_ρᵀ η̇_ρ + h_W, with ``J1`` = J_ρ t1 and η̇ transmitter first (C_tau's rows)."""
    n_t = C_tau.shape[0]
    return _mv(I_S, w) + J1 * alpha_rate + _mtv(C_tau, eta_rate[:n_t]) + _mtv(C_rho, eta_rate[n_t:]) + h


def derivative(t, y, I_tau, J_rho, w2_tau, w2_rho, c_tau, c_rho, C_tau, C_tilde_rho, rotates, profile, Wk, Ak, Bk,
               Ck, Dk, feedforward, control, held):
    """y' at time t (s). Plant: I_tau (3, 3) I_τ* and J_rho (3, 3) J′_ρ (kg·m²), w2_* the
    squared cantilever ω (rad²/s²), c_* the modal damping 2ζω (1/s), C_tau (n_τ, 3), C_tilde_rho (n_ρ, 3) C̃_ρ, rotates (bool, R =
    ^ρC^t(α) or 1). profile (8,) CommandProfile.as_array(). Control: the continuous controller
    block (brm_dyn.control.laws.ControlBlock) Wk (n_e, N_MEASUREMENT), Ak (n_K, n_K), Bk (n_K,
    n_e), Ck (3, n_K), Dk (3, n_e); feedforward the Eq 5 term's Feedforward.code; control
    CONTROL_*; held (3,) the ḣ_W (N·m) applied when control is CONTROL_HELD."""
    n_t = w2_tau.shape[0]
    n_e = n_t + w2_rho.shape[0]
    o_ed = N_RIGID + n_e
    o_k = N_RIGID + 2 * n_e
    dy = np.zeros(y.shape[0])
    w = y[OMEGA:OMEGA + 3].copy()
    a, a_d = y[ALPHA], y[ALPHA_RATE]
    h = y[WHEEL:WHEEL + 3].copy()
    w_c = y[OMEGA_C:OMEGA_C + 3].copy()
    eta = y[N_RIGID:o_ed]
    eta_d = y[o_ed:o_k].copy()

    a_dd = profile[6] * np.sin(profile[7] * t)
    w_c_dot = profile[0:3] * np.sin(profile[3:6] * t)
    ca, sa = np.cos(a), np.sin(a)
    Cr = np.array([[1.0, 0.0, 0.0], [0.0, ca, sa], [0.0, -sa, ca]])
    dCr = np.array([[0.0, 0.0, 0.0], [0.0, -sa, ca], [0.0, -ca, -sa]])
    JC = _mm(J_rho, Cr)
    J = _mm(Cr.T, JC)
    dJ = _mm(dCr.T, JC) + _mm(Cr.T, _mm(J_rho, dCr))
    I_S = I_tau + J
    if rotates:
        R, dR = Cr, dCr * a_d
    else:
        # the identity as a literal like Cr's: np.eye would be one more numba implementation to compile
        R, dR = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), np.zeros((3, 3))
    C_rho = _mm(C_tilde_rho, R)
    w_rho = w.copy()
    w_rho[0] += a_d
    J1 = J[:, 0].copy()  # J_ρ t1

    h_dot = np.zeros(3)
    if control == CONTROL_CONTINUOUS:
        e = _mv(Wk, attitude_measurement(y))
        xk = y[o_k:].copy()
        h_dot = _mv(Ck, xk) + _mv(Dk, e)
        _put(dy, o_k, _mv(Ak, xk) + _mv(Bk, e))
        if feedforward != _FF_NONE:
            m_ff = _mv(I_S, w_c_dot) + _cross(w_c, _mv(I_S, w_c) + h)
            if feedforward == _FF_FULL:
                w_ca = w_c.copy()
                w_ca[0] += a_d
                m_ff += _mv(dJ * a_d, w_ca) + J1 * a_dd + _cross(w_c, J1 * a_d)
            h_dot = h_dot - m_ff
    elif control == CONTROL_HELD:
        h_dot = held.copy()

    H = angular_momentum(I_S, w, J1, a_d, C_tau, C_rho, eta_d, h)
    # Eq 6 right-hand side: −ḣ_W − ω × H − İ_ρ ω_ρ − J_ρ α̈ t1 − Ċ_ρᵀ η̇_ρ
    torque = -h_dot - _cross(w, H) - _mv(dJ * a_d, w_rho) - J1 * a_dd - _mtv(dR, _mtv(C_tilde_rho, eta_d[n_t:]))
    # receiver modal forcing without ω̇: C̃_ρ (R α̈ t1 + Ṙ ω_ρ) (Eq 7 in the coupling frame)
    g_rho = _mv(C_tilde_rho, R[:, 0] * a_dd + _mv(dR, w_rho))
    f_tau = w2_tau * eta[:n_t] + c_tau * eta_d[:n_t]
    f_rho = g_rho + w2_rho * eta[n_t:] + c_rho * eta_d[n_t:]
    rhs_w = torque + _mtv(C_tau, f_tau) + _mtv(C_rho, f_rho)
    w_dot = _solve3(I_S - _mm(C_tau.T, C_tau) - _mm(C_rho.T, C_rho), rhs_w)
    # Eq 23 first row for each body
    _put(dy, o_ed, -_mv(C_tau, w_dot) - f_tau)
    _put(dy, o_ed + n_t, -_mv(C_rho, w_dot) - f_rho)
    _put(dy, N_RIGID, eta_d)
    # quaternion kinematics, for the attitude and the command
    _put(dy, Q, _quaternion_rate(y[Q:Q + 4], w))
    _put(dy, OMEGA, w_dot)
    dy[ALPHA] = a_d
    dy[ALPHA_RATE] = a_dd
    _put(dy, WHEEL, h_dot)
    _put(dy, Q_C, _quaternion_rate(y[Q_C:Q_C + 4], w_c))
    _put(dy, OMEGA_C, w_c_dot)
    return dy


# The small kernels ``derivative`` calls: brm_dyn.simulation.compiled registers them with numba
# (register_jitable) before compiling ``derivative``, so this module imports no numba.
KERNELS = (_mv, _mtv, _mm, _put, _solve3, _cross, _quaternion_rate, attitude_measurement, angular_momentum)
