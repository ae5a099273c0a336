"""Wheel control law (thesis Eq 8) and the generalized second-order compensators (Eq 19–21).

Units: gains k (N·m, since q_E is dimensionless), time constants τ (s), torques (N·m),
rates (rad/s), filter frequencies ω_z, ω_p (rad/s), damping ratios dimensionless. Vectors are
in t-frame components (transmitter body frame {B}), axis order (t1, t2, t3).

Eq 8 (PD law): ḣ_W,i = k_i (q_iE q_4E + τ_i ω_iE), with q_E the error quaternion (actual
attitude relative to the command, scalar last) and ω_E = ω − ω_c. The wheels push back on the
spacecraft with −ḣ_W, so one axis linearizes (q_iE ≈ θ/2, q_4E ≈ 1) to

    I θ̈ + k τ θ̇ + (k/2) θ = 0,   ω_n = √(k / (2I)),   ζ = τ ω_n

(Wie's form 2 k q_iE q_4E has ω_n = √(k/I); Eq 8 drops the 2, so its ω_n is 1/√2 of that).

Eq 19 (Wie): H(s) = (s²/ω_z² + 2ζ_z s/ω_z + 1) / (s²/ω_p² + 2ζ_p s/ω_p + 1), unit DC gain,
high-frequency gain K_∞ = (ω_p/ω_z)², i.e. 40 log10(ω_p/ω_z) dB. Lead/lag: ζ_z = ζ_p = ζ_c,
Eq 20 max phase at ω_c = √(ω_z ω_p) (lead for ω_p > ω_z, lag for ω_p < ω_z). Notch:
ω_z = ω_p = ω_c, |H(jω_c)| = |ζ_z|/ζ_p (20 log10 dB); minimum-phase for ζ_z ≥ 0, non-minimum
phase (zeros in the right half plane, for undamped plants) for −ζ_p < ζ_z < 0.

Eq 21 as printed, ω_{1,2}/ω_c = √(2ζ_zζ_p + 1) ∓ √((2ζ_zζ_p + 1)² − 1), is not where the
notch phase is extreme: with x = ω/ω_c the phase is atan(2ζ_z x/(1−x²)) − atan(2ζ_p x/(1−x²)),
stationary at 2x/(1−x²) = 1/√(ζ_zζ_p), so (ω_{1,2}/ω_c)² = (2ζ_zζ_p + 1) ∓ √((2ζ_zζ_p + 1)² − 1)
— the outer square root covers the whole expression (then ω_1 ω_2 = ω_c², the symmetry in
log ω that the printed form lacks). ``notch_phase_extrema`` uses the corrected form;
tests/brm_dyn/control/test_laws.py checks both against the numeric extrema.

The controller as one LTI block (``ControlBlock``): from the attitude-error measurement m
(``MEASUREMENT``: Eq 8's q_iE q_4E and ω_iE per axis) to the wheel torque ḣ_W, built by a law
factory registered by name (``register_law``; the built-in ``"pd"`` is Eq 8, the ``Controller``'s
Eq 19–21 compensators go in series after any law). The nonlinear simulation (its compiled
right-hand side gets the block's matrices), the linear closed loop and the sweeps all take the
block from ``Controller.block()``. The Eq 5 feedforward (``Feedforward``) is a separate term
added to the block's output, not part of it.
"""

import enum
import math
from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg

from brm_dyn.errors import ControlInputError, check


def _positive(value, name: str, unit: str) -> float:
    ok = isinstance(value, (int, float, np.floating)) and math.isfinite(value) and value > 0
    check(ok, ControlInputError, name, value, f"a finite number > 0 ({unit})")
    return float(value)


def _finite(value, name: str) -> float:
    ok = isinstance(value, (int, float, np.floating)) and math.isfinite(value)
    check(ok, ControlInputError, name, value, "a finite number")
    return float(value)


# Eq 8's gain k and time constant τ: the thesis's gains are 1e6..1e8 N·m (critical gains are
# scanned up to 1e11, brm_dyn.control.linear); above these bounds the products overflow, not the physics.
GAIN_RANGE_N_M = (0.0, 1e12)
TIME_CONSTANT_RANGE_S = (0.0, 1e3)
UPPER = {"gain": GAIN_RANGE_N_M[1], "time_constant": TIME_CONSTANT_RANGE_S[1]}
# how a sampled controller's continuous parts are discretized (Controller.discretization): the
# ZOH equivalent (exact for a held input) or the bilinear (Tustin) one
DISCRETIZATIONS = ("zoh", "tustin")


def _per_axis_positive(value, name: str, unit: str) -> np.ndarray:
    """(3,) from a scalar or one value per axis, each > 0 and, for a gain or time constant, at
    most its bound (:data:`GAIN_RANGE_N_M`, :data:`TIME_CONSTANT_RANGE_S`)."""
    v = np.asarray(value, dtype=float)
    hi = UPPER.get(name, math.inf)
    ok = v.shape in ((), (3,)) and bool(np.all(np.isfinite(v)) and np.all(v > 0) and np.all(v <= hi))
    check(ok, ControlInputError, name, v.tolist(), f"finite numbers 0 < value ≤ {hi:g} ({unit}), scalar or one per axis")
    return np.broadcast_to(v, (3,)).copy()


def bilinear(A, B, C, D, T: float) -> tuple:
    """(A_d, B_d, C_d, D_d), the bilinear (Tustin) equivalent of sample period T (s), s ←
    (2/T)(z − 1)/(z + 1): with W = (1 − A T/2)⁻¹, A_d = W (1 + A T/2), B_d = W B T, C_d = C W,
    D_d = D + C W B T/2 (scipy.signal.cont2discrete's "bilinear" realization). B (n, m), C (p, n)."""
    n = A.shape[0]
    W = np.linalg.inv(np.eye(n) - 0.5 * T * A)
    Bd = W @ B * T
    return W @ (np.eye(n) + 0.5 * T * A), Bd, C @ W, D + 0.5 * C @ Bd


@dataclass(frozen=True)
class PDLaw:
    """Eq 8 with gains k_i (N·m) and time constants τ_i (s), scalars or one per axis (> 0)."""

    gain: object
    time_constant: object

    def __post_init__(self):
        for key, unit in (("gain", "N·m"), ("time_constant", "s")):
            object.__setattr__(self, key, _per_axis_positive(getattr(self, key), key, unit))

    def wheel_rate(self, q_error, omega_error) -> np.ndarray:
        """ḣ_W = k (q_E,vec q_4E + τ ω_E) (N·m); q_error (4,) scalar last, omega_error = ω − ω_c
        (3,) rad/s, t frame."""
        return self.gain * (q_error[:3] * q_error[3] + self.time_constant * omega_error)


def hold_transition(A, B, tau: float) -> tuple:
    """(Φ, Γ) = (e^{A τ}, ∫₀^τ e^{A s} ds B) for an input held constant over τ (s), by the block
    exponential expm([[A, B], [0, 0]] τ); B is (n, m)."""
    n, m = B.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A, B
    e = scipy.linalg.expm(block * tau)
    return e[:n, :n], e[:n, n:]


@dataclass(frozen=True)
class StateSpace:
    """ẋ = A x + B u, y = C x + D u, single input and output (SISO)."""

    A: np.ndarray  # (n, n)
    B: np.ndarray  # (n,)
    C: np.ndarray  # (n,)
    D: float

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    def series(self, other: "StateSpace") -> "StateSpace":
        """``other`` after ``self`` (u → self → other → y)."""
        n1, n2 = self.n_states, other.n_states
        A = np.zeros((n1 + n2, n1 + n2))
        A[:n1, :n1] = self.A
        A[n1:, :n1] = np.outer(other.B, self.C)
        A[n1:, n1:] = other.A
        B = np.concatenate([self.B, other.B * self.D])
        C = np.concatenate([other.D * self.C, other.C])
        return StateSpace(A, B, C, other.D * self.D)

    def zero_order_hold(self, sample_period_s: float) -> "StateSpace":
        """The ZOH-equivalent discrete system x_{k+1} = A x_k + B u_k, y_k = C x_k + D u_k of
        sample period T_s (s), by the block exponential expm([[A, B], [0, 0]] T_s)."""
        phi, gamma = hold_transition(self.A, self.B[:, None], sample_period_s)
        return StateSpace(phi, gamma[:, 0], self.C, self.D)

    def tustin(self, sample_period_s: float) -> "StateSpace":
        """The bilinear (Tustin) equivalent of sample period T_s (s) (:func:`bilinear`)."""
        A, B, C, D = bilinear(self.A, self.B[:, None], self.C[None, :], np.array([[self.D]]), sample_period_s)
        return StateSpace(A, B[:, 0], C[0], float(D[0, 0]))

    def discretized(self, sample_period_s: float, method: str) -> "StateSpace":
        """The discrete equivalent by ``method`` (one of :data:`DISCRETIZATIONS`)."""
        return {"zoh": self.zero_order_hold, "tustin": self.tustin}[method](sample_period_s)

    def transfer(self, s) -> np.ndarray:
        """C (s1 − A)⁻¹ B + D at the complex points ``s``."""
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        eye = np.eye(self.n_states)
        return np.array([self.C @ np.linalg.solve(z * eye - self.A, self.B) + self.D for z in s])


IDENTITY = StateSpace(np.zeros((0, 0)), np.zeros(0), np.zeros(0), 1.0)


@dataclass(frozen=True)
class SecondOrderFilter:
    """Eq 19's H(s): ω_z, ω_p (rad/s) > 0, ζ_p > 0 (stable poles), ζ_z any finite value."""

    omega_z: float
    omega_p: float
    zeta_z: float
    zeta_p: float

    def __post_init__(self):
        _positive(self.omega_z, "omega_z", "rad/s")
        _positive(self.omega_p, "omega_p", "rad/s")
        _finite(self.zeta_z, "zeta_z")
        _positive(self.zeta_p, "zeta_p", "dimensionless; poles in the left half plane")

    def __call__(self, s) -> np.ndarray:
        s = np.asarray(s, dtype=complex)
        num = (s / self.omega_z) ** 2 + 2.0 * self.zeta_z * s / self.omega_z + 1.0
        den = (s / self.omega_p) ** 2 + 2.0 * self.zeta_p * s / self.omega_p + 1.0
        return num / den

    def frequency_response(self, omega) -> np.ndarray:
        """H(jω) for ω (rad/s)."""
        return self(1j * np.asarray(omega, dtype=float))

    def gain_db(self, omega) -> np.ndarray:
        return 20.0 * np.log10(np.abs(self.frequency_response(omega)))

    def phase_rad(self, omega) -> np.ndarray:
        """Continuous phase of H(jω) for ω > 0 (rad): arg(numerator) − arg(denominator), each
        in (−π, π], so the non-minimum-phase notch runs 0 → −2π instead of wrapping."""
        x = np.asarray(omega, dtype=float)
        num = np.arctan2(2.0 * self.zeta_z * x / self.omega_z, 1.0 - (x / self.omega_z) ** 2)
        den = np.arctan2(2.0 * self.zeta_p * x / self.omega_p, 1.0 - (x / self.omega_p) ** 2)
        return num - den

    @property
    def k_infinity_db(self) -> float:
        """High-frequency gain 20 log10 |H(j∞)| = 40 log10(ω_p/ω_z) dB."""
        return 40.0 * math.log10(self.omega_p / self.omega_z)

    def state_space(self) -> StateSpace:
        """Controllable canonical realization of H(s) = g (s² + b1 s + b0)/(s² + a1 s + a0),
        g = ω_p²/ω_z²: D = g, C = g (b0 − a0, b1 − a1), states (x, ẋ) of 1/(s² + a1 s + a0)."""
        g = (self.omega_p / self.omega_z) ** 2
        b1, b0 = 2.0 * self.zeta_z * self.omega_z, self.omega_z**2
        a1, a0 = 2.0 * self.zeta_p * self.omega_p, self.omega_p**2
        A = np.array([[0.0, 1.0], [-a0, -a1]])
        return StateSpace(A, np.array([0.0, 1.0]), g * np.array([b0 - a0, b1 - a1]), g)


def cascade(filters) -> StateSpace:
    """The series connection of the SecondOrderFilter ``filters`` (IDENTITY for none)."""
    out = IDENTITY
    for f in filters:
        check(isinstance(f, SecondOrderFilter), ControlInputError, "filters", type(f).__name__,
              "SecondOrderFilter instances")
        out = out.series(f.state_space())
    return out


def block_diagonal(filters) -> tuple:
    """(A, B, C, D) of the three axes' SISO compensators as one block-diagonal 3-in 3-out system."""
    A = scipy.linalg.block_diag(*(f.A for f in filters)) if any(f.n_states for f in filters) else np.zeros((0, 0))
    n = A.shape[0]
    B, C, start = np.zeros((n, 3)), np.zeros((3, n)), 0
    for i, f in enumerate(filters):
        B[start:start + f.n_states, i] = f.B
        C[i, start:start + f.n_states] = f.C
        start += f.n_states
    return np.ascontiguousarray(A), B, C, np.array([f.D for f in filters], dtype=float)


def lead_lag(omega_z, omega_p, zeta_z, zeta_p=None) -> SecondOrderFilter:
    """Eq 19 lead (ω_p > ω_z) or lag (ω_p < ω_z) filter; ζ_p defaults to ζ_z (= ζ_c, Eq 20)."""
    zeta_p = zeta_z if zeta_p is None else zeta_p
    _positive(zeta_z, "zeta_z", "dimensionless, a minimum-phase lead/lag filter")
    check(omega_z != omega_p, ControlInputError, "omega_p", omega_p,
          f"≠ omega_z = {omega_z} rad/s (equal frequencies make a notch)")
    return SecondOrderFilter(omega_z, omega_p, zeta_z, zeta_p)


def notch(omega_c, zeta_z, zeta_p) -> SecondOrderFilter:
    """Minimum-phase notch at ω_c (rad/s): 0 ≤ ζ_z < ζ_p (typical ζ_z = 0, ζ_p = 1)."""
    _positive(zeta_p, "zeta_p", "dimensionless")
    check(isinstance(zeta_z, (int, float)) and 0 <= zeta_z < zeta_p, ControlInputError, "zeta_z",
          zeta_z, f"[0, zeta_p = {zeta_p}) for a minimum-phase notch")
    return SecondOrderFilter(omega_c, omega_c, zeta_z, zeta_p)


def nmp_notch(omega_c, zeta_z, zeta_p) -> SecondOrderFilter:
    """Non-minimum-phase notch at ω_c (rad/s): −ζ_p < ζ_z < 0 (thesis: ζ_z = −1e-5, ζ_p = 0.7–1)."""
    _positive(zeta_p, "zeta_p", "dimensionless")
    check(isinstance(zeta_z, (int, float)) and -zeta_p < zeta_z < 0, ControlInputError, "zeta_z",
          zeta_z, f"(−zeta_p, 0) = ({-zeta_p}, 0) for a non-minimum-phase notch")
    return SecondOrderFilter(omega_c, omega_c, zeta_z, zeta_p)


def lead_lag_max_phase(omega_z, omega_p, zeta_c) -> tuple[float, float]:
    """Eq 20: (φ_max (rad, > 0 lead, < 0 lag), ω_c = √(ω_z ω_p) (rad/s)) of the ζ_z = ζ_p = ζ_c
    filter: cos φ_max = (a² − b²)/(a² + b²), a = 2ζ_c √(ω_p/ω_z), b = ω_p/ω_z − 1."""
    wz, wp = _positive(omega_z, "omega_z", "rad/s"), _positive(omega_p, "omega_p", "rad/s")
    z = _positive(zeta_c, "zeta_c", "dimensionless")
    r = wp / wz
    a2, b2 = (2.0 * z * math.sqrt(r)) ** 2, (r - 1.0) ** 2
    return math.copysign(math.acos((a2 - b2) / (a2 + b2)), r - 1.0), math.sqrt(wz * wp)


def notch_phase_extrema(omega_c, zeta_z, zeta_p) -> tuple[float, float]:
    """Eq 21 (corrected, module docstring): (ω_1, ω_2) in rad/s, the maximum phase lag (below
    ω_c) and lead (above ω_c) of the minimum-phase notch; needs ζ_z ζ_p > 0."""
    wc = _positive(omega_c, "omega_c", "rad/s")
    p = _finite(zeta_z, "zeta_z") * _positive(zeta_p, "zeta_p", "dimensionless")
    check(p > 0, ControlInputError, "zeta_z * zeta_p", p,
          "> 0 (otherwise the notch phase has no interior extremum)")
    c = 2.0 * p + 1.0
    d = math.sqrt(c * c - 1.0)
    return wc * math.sqrt(c - d), wc * math.sqrt(c + d)


def single_axis_loop(inertia, coupling, omega, gain, time_constant, filters=()) -> np.ndarray:
    """Closed-loop matrix A (ẋ = A x) of one linearized axis with flexible modes and Eq 8.

    Plant (Eq 16/22 reduced to one rotation θ about the axis): I θ̈ + cᵀ η̈ = u,
    η̈ + c θ̈ + Ω² η = 0 (``inertia`` I kg·m², ``coupling`` c (n,) kg^½·m, ``omega`` Ω (n,)
    rad/s); control u = −H(s)[k (θ/2 + τ θ̇)] (the wheel torque −ḣ_W, ``filters`` in series).
    State x = (θ, η, θ̇, η̇, filter states)."""
    I = _positive(inertia, "inertia", "kg·m²")
    c = np.atleast_1d(np.asarray(coupling, dtype=float))
    w = np.atleast_1d(np.asarray(omega, dtype=float))
    check(c.shape == w.shape and c.ndim == 1, ControlInputError, "coupling (shape)", c.shape,
          f"equal to omega's {w.shape}")
    k, tau = _positive(gain, "gain", "N·m"), _positive(time_constant, "time_constant", "s")
    n = w.size + 1
    M = np.eye(n)
    M[0, 0] = I
    M[0, 1:] = M[1:, 0] = c
    check(np.linalg.eigvalsh(M)[0] > 0, ControlInputError, "coupling", c.tolist(),
          f"Σ c² < inertia = {I} kg·m² (positive definite mass)")
    Minv = np.linalg.inv(M)
    K = np.diag(np.concatenate([[0.0], w**2]))
    f = cascade(filters)
    nf = f.n_states
    e_row = np.zeros(2 * n + nf)  # e = k (θ/2 + τ θ̇)
    e_row[0], e_row[n] = 0.5 * k, k * tau
    u_row = np.zeros(2 * n + nf)  # u = −(C x_f + D e)
    u_row[2 * n:] = -f.C
    u_row -= f.D * e_row
    A = np.zeros((2 * n + nf, 2 * n + nf))
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n] = -Minv @ K
    A[n:2 * n] += np.outer(Minv[:, 0], u_row)
    A[2 * n:, 2 * n:] = f.A
    A[2 * n:] += np.outer(f.B, e_row)
    return A


def max_real_pole(A) -> float:
    """Largest real part of the eigenvalues of A (1/s): > 0 is unstable."""
    return float(np.max(np.linalg.eigvals(A).real))


def critical_gain(loop, k_low, k_high, rtol=1e-6) -> float:
    """The gain k in [k_low, k_high] where ``loop(k)`` (a closed-loop A) first loses stability,
    by root finding on max Re λ(k); needs stable at k_low and unstable at k_high."""
    lo, hi = _positive(k_low, "k_low", "N·m"), _positive(k_high, "k_high", "N·m")
    s_lo, s_hi = max_real_pole(loop(lo)), max_real_pole(loop(hi))
    check(s_lo < 0 < s_hi, ControlInputError, "k_low, k_high", (lo, hi),
          f"a bracket with max Re λ < 0 at k_low (got {s_lo:.3e}) and > 0 at k_high (got {s_hi:.3e})")
    import scipy.optimize  # on use: a simulation needs none of it

    return float(scipy.optimize.brentq(lambda k: max_real_pole(loop(k)), lo, hi, rtol=rtol))


# What the controller block sees, in order (t frame; q_E the attitude relative to the command,
# scalar last; ω_E = ω − ω_c in rad/s): brm_dyn.simulation.dynamics.attitude_measurement computes
# it in the nonlinear run, brm_dyn.control.linear linearizes it (q_iE q_4E ≈ θ_i/2, ω_E ≈ θ̇).
MEASUREMENT = ("q1E*q4E", "q2E*q4E", "q3E*q4E", "omega1E (rad/s)", "omega2E (rad/s)", "omega3E (rad/s)")


def _matrix(value, name: str, shape) -> np.ndarray:
    """``value`` as a finite float (rows, cols) array of ``shape`` (None: any size; an empty
    value takes the shape with None as 0)."""
    a = np.asarray(value, dtype=float)
    if a.size == 0:
        a = a.reshape(tuple(0 if want is None else want for want in shape))
    ok = a.ndim == 2 and all(want is None or got == want for got, want in zip(a.shape, shape))
    check(ok and bool(np.all(np.isfinite(a))), ControlInputError, f"ControlBlock.{name} (shape)", a.shape,
          f"finite, {' x '.join('n' if w is None else str(w) for w in shape)}")
    return np.ascontiguousarray(a)


@dataclass(frozen=True)
class ControlBlock:
    """The attitude controller as one LTI block from the measurement m (MEASUREMENT, 6) to the
    wheel torque ḣ_W (3, N·m, t frame), the Eq 5 feedforward aside:

        e = W m,   x' = A x + B e,   ḣ_W = C x + D e

    x' = ẋ (continuous, ``sample_period_s`` None) or x_{k+1} (discrete: m sampled every T_s, ḣ_W
    held). A (n, n), B (n, n_e), C (3, n), D (3, n_e); W (n_e, 6) a static blend of the
    measurement applied first, the identity if None (the built-in PD's per-axis (1, τ_i): the
    kernel then forms q_iE q_4E + τ_i ω_iE before the gain, as Eq 8 writes it). ``states``: a
    name per state (default controller_1 …). As one (A, B, C, D) on m: (A, B W, C, D W)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    W: np.ndarray | None = None
    sample_period_s: float | None = None
    states: tuple = ()

    def __post_init__(self):
        W = _matrix(np.eye(len(MEASUREMENT)) if self.W is None else self.W, "W", (None, len(MEASUREMENT)))
        A = _matrix(self.A, "A", (None, None))
        n, n_e = A.shape[0], W.shape[0]
        check(A.shape == (n, n), ControlInputError, "ControlBlock.A (shape)", A.shape, "square")
        for key, value in (("A", A), ("W", W), ("B", _matrix(self.B, "B", (n, n_e))),
                           ("C", _matrix(self.C, "C", (3, n))), ("D", _matrix(self.D, "D", (3, n_e)))):
            object.__setattr__(self, key, value)
        if self.sample_period_s is not None:
            _positive(self.sample_period_s, "sample_period_s", "s")
        names = tuple(self.states) or tuple(f"controller_{j + 1}" for j in range(n))
        check(len(names) == n, ControlInputError, "ControlBlock.states", len(names), f"{n} names, one per state")
        object.__setattr__(self, "states", names)

    @property
    def n_states(self) -> int:
        return self.A.shape[0]

    @property
    def is_discrete(self) -> bool:
        return self.sample_period_s is not None

    def followed_by(self, A2, B2, C2, D2, states=()) -> "ControlBlock":
        """This block with the 3-in 3-out system (A2, B2, C2, D2) (same time base) after its output."""
        n1, n2 = self.n_states, A2.shape[0]
        A = np.zeros((n1 + n2, n1 + n2))
        A[:n1, :n1], A[n1:, :n1], A[n1:, n1:] = self.A, B2 @ self.C, A2
        return ControlBlock(A, np.vstack([self.B, B2 @ self.D]), np.hstack([D2 @ self.C, C2]), D2 @ self.D, self.W,
                            self.sample_period_s, self.states + tuple(states))

    def zero_order_hold(self, sample_period_s: float) -> "ControlBlock":
        """The ZOH-equivalent discrete block of sample period T_s (s) of a continuous one."""
        check(not self.is_discrete, ControlInputError, "ControlBlock.sample_period_s", self.sample_period_s,
              "None (only a continuous block is discretized)")
        phi, gamma = hold_transition(self.A, self.B, sample_period_s)
        return replace(self, A=phi, B=gamma, sample_period_s=sample_period_s)

    def tustin(self, sample_period_s: float) -> "ControlBlock":
        """The bilinear (Tustin) discrete block of sample period T_s (s) of a continuous one."""
        check(not self.is_discrete, ControlInputError, "ControlBlock.sample_period_s", self.sample_period_s,
              "None (only a continuous block is discretized)")
        A, B, C, D = bilinear(self.A, self.B, self.C, self.D, sample_period_s)
        return replace(self, A=A, B=B, C=C, D=D, sample_period_s=sample_period_s)

    def discretized(self, sample_period_s: float, method: str) -> "ControlBlock":
        """The discrete block by ``method`` (one of :data:`DISCRETIZATIONS`)."""
        return {"zoh": self.zero_order_hold, "tustin": self.tustin}[method](sample_period_s)

    def transfer(self, s) -> np.ndarray:
        """(3, 6) complex: (C (s1 − A)⁻¹ B + D) W at one complex s (or z for a discrete block)."""
        K = self.D.astype(complex)
        if self.n_states:
            K = K + self.C @ np.linalg.solve(s * np.eye(self.n_states) - self.A, self.B)
        return K @ self.W


LAWS = {}
PD_LAW = "pd"


def register_law(name: str, factory) -> None:
    """Register the control law ``name``: ``factory(gain, **parameters) -> ControlBlock``, with
    ``gain`` (3,) the per-axis loop gain k_i (N·m; what critical_gains scans) and the law's own
    keyword ``parameters`` (Controller.parameters, Case.law_parameters). A name registered again
    is replaced."""
    check(isinstance(name, str) and name != "" and callable(factory), ControlInputError, "law", name,
          "a non-empty name and a callable factory(gain, **parameters) -> ControlBlock")
    LAWS[name] = factory


def law_block(name: str, gain, **parameters) -> ControlBlock:
    """The registered law ``name``'s block at ``gain`` (N·m, scalar or per axis, > 0)."""
    check(name in LAWS, ControlInputError, "law", name, f"one of {sorted(LAWS)} (register_law)")
    block = LAWS[name](_per_axis_positive(gain, "gain", "N·m"), **parameters)
    check(isinstance(block, ControlBlock), ControlInputError, f"law {name!r} factory result", type(block).__name__,
          "a ControlBlock")
    return block


def pd_block(gain, time_constant) -> ControlBlock:
    """Eq 8 as a static block: W = (1, τ_i) per axis, D = diag(k_i), so ḣ_W,i = k_i (q_iE q_4E
    + τ_i ω_iE); gain (N·m) and time_constant (s) scalar or per axis, > 0."""
    pd = PDLaw(gain, time_constant)
    return ControlBlock(np.zeros((0, 0)), np.zeros((0, 3)), np.zeros((3, 0)), np.diag(pd.gain),
                        np.hstack([np.eye(3), np.diag(pd.time_constant)]))


register_law(PD_LAW, pd_block)


class Feedforward(enum.Enum):
    """Eq 5 open-loop torque at the commanded motion, applied through the wheels.
    NONE: PD only (the thesis's runs, CSI-NOTES). TRANSMITTER: I_S ω̇_c + ω_c × (I_S ω_c + h_W)
    (the commanded transmitter slew, the gimbal reaction left to the PD). FULL: all of Eq 5.
    The values are the CLIs' and the sweeps' spelling; ``code`` the compiled right-hand side's."""

    NONE = "none"
    TRANSMITTER = "transmitter"
    FULL = "full"

    @property
    def code(self) -> int:
        """0, 1, 2 in member order (brm_dyn.simulation.dynamics.derivative's ``feedforward``)."""
        return list(Feedforward).index(self)


# The thesis's Figure 18–32 runs: τ = 0.01 s for every axis, Eq 8 without the Eq 5 feedforward.
THESIS_TIME_CONSTANT_S = 0.01


@dataclass(frozen=True)
class Controller:
    """The attitude controller: Eq 8 gains k (N·m) and time constants τ (s), scalar or per axis;
    ``compensators``: one tuple of SecondOrderFilter per axis (t1, t2, t3) or a single tuple used
    for every axis, in series after the PD; ``feedforward`` (Eq 5). Sampled-data options:
    ``sample_period_s`` T_s (None: continuous) samples the state and holds ḣ_W over each period
    (zero-order hold), its continuous parts then run as their ``discretization`` equivalents
    (``"zoh"``, the default, or ``"tustin"``); ``loop_delay_s`` applies each sample's output that
    much later (needs a sample period). ``law``: a registered law (register_law; the built-in
    "pd" is Eq 8 with ``time_constant``), given ``gain`` and the ``parameters`` ((name, value)
    pairs or a dict) as keywords; ``block()`` is what every model of the loop uses."""

    gain: object = 5000.0
    time_constant: object = 0.3
    compensators: tuple = ()
    feedforward: Feedforward = Feedforward.TRANSMITTER
    sample_period_s: float | None = None
    loop_delay_s: float = 0.0
    law: str = PD_LAW
    parameters: tuple = ()
    discretization: str = "zoh"

    def __post_init__(self):
        check(isinstance(self.feedforward, Feedforward), ControlInputError, "feedforward",
              self.feedforward, f"one of {[f.value for f in Feedforward]}")
        check(self.discretization in DISCRETIZATIONS, ControlInputError, "discretization", self.discretization,
              f"one of {list(DISCRETIZATIONS)}")
        if self.sample_period_s is not None:
            _positive(self.sample_period_s, "sample_period_s", "s")
        d = self.loop_delay_s
        check(isinstance(d, (int, float)) and math.isfinite(d) and d >= 0
              and (d == 0 or self.sample_period_s is not None), ControlInputError, "loop_delay_s", d,
              "a finite number ≥ 0 (s), > 0 only with a sample_period_s")
        object.__setattr__(self, "parameters", tuple(dict(self.parameters).items()))
        self.block()

    @classmethod
    def thesis(cls, gain, compensators=(), **options) -> "Controller":
        """The thesis's configuration: τ = 0.01 s, no feedforward (Figures 18–20)."""
        return cls(gain, THESIS_TIME_CONSTANT_S, compensators, Feedforward.NONE, **options)

    def pd_law(self) -> PDLaw:
        return PDLaw(self.gain, self.time_constant)

    def block(self) -> ControlBlock:
        """The controller as one LTI block: the law's block, the compensators in series (their
        states named filter_t<axis>_<j>), discretized at ``sample_period_s`` by
        ``discretization`` if the loop is sampled (a law may return a discrete block itself, at
        the controller's sample period). Built once per controller (it is immutable): every
        model of the loop and the validation share it; a law registered again afterwards
        changes the controllers built after it, not this one."""
        built = self.__dict__.get("_built_block")
        if built is None:
            built = self._build_block()
            object.__setattr__(self, "_built_block", built)
        return built

    def _build_block(self) -> ControlBlock:
        params = dict(self.parameters)
        if self.law == PD_LAW:
            params.setdefault("time_constant", self.time_constant)
        law = law_block(self.law, self.gain, **params)
        T = self.sample_period_s
        check(not law.is_discrete or law.sample_period_s == T, ControlInputError,
              f"law {self.law!r} sample_period_s", law.sample_period_s, f"the controller's ({T} s)")
        filters = self.per_axis_filters()
        if law.is_discrete:
            filters = tuple(f.discretized(T, self.discretization) for f in filters)
        names = tuple(f"filter_t{i + 1}_{j + 1}" for i, f in enumerate(filters) for j in range(f.n_states))
        A2, B2, C2, D2 = block_diagonal(filters)
        out = law.followed_by(A2, B2, C2, np.diag(D2), names)
        return out if T is None or out.is_discrete else out.discretized(T, self.discretization)

    def per_axis_filters(self) -> tuple:
        """(H_1, H_2, H_3): each axis's compensators in series (IDENTITY where there are none)."""
        comp = tuple(self.compensators)
        if len(comp) == 3 and all(isinstance(c, (tuple, list)) for c in comp):
            return tuple(cascade(c) for c in comp)
        return (cascade(comp),) * 3
