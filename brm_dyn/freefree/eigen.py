"""Eq 24–25: free-free eigenvalues of the two-body spacecraft over the gimbal angle α.

Eq 24, in the coordinates x = (q_τ, q_ρ, U) (modal coordinates with unit modal mass, then the
n_r rigid DOF of {B} at B*: n_r = 6 (tx ty tz rx ry rz; m, rad) or 3 (rx ry rz, the thesis's
rotation-only variant)):

    M = [[1, 0, M_τEO], [0, 1, M_ρEO], [M_τEOᵀ, M_ρEOᵀ, M_ARO]],   K = diag(ω_τ², ω_ρ², 0),

and Eq 25 is det(λ M − K) = 0 (λ = ω², 1/s²; the thesis writes det{λ² 1 − M⁻¹K}). All angles
are solved in one batch (stacked (n_α, N, N) arrays through numpy's batched LAPACK). The input
must have Eq 24's structure: M_ee = 1 (unit modal mass, Eq 12), K = diag(ω², 0) with every
ω > 0 and no stiffness on the rigid DOF. Two methods:

- ``condensed`` (default, any M with invertible M_ARO, in particular an indefinite M): the
  rigid DOF carry no stiffness, so the last block row gives Ü = −D q̈, D = M_ARO⁻¹ Cᵀ
  (C = [M_τEO; M_ρEO]), and the elastic problem is Ω² q = λ S q with the Schur complement
  S = 1 − C M_ARO⁻¹ Cᵀ (symmetric, possibly indefinite). With Ω² positive definite this is
  the symmetric standard problem Ω⁻¹ S Ω⁻¹ z = μ z, μ = 1/λ: all N_e roots are real even when
  M is indefinite, λ < 0 exactly for the negative eigenvalues of S, and the n_r rigid modes
  (0; u) have λ = 0 exactly (the separation is structural). Mode x = (q, −D q), q = Ω⁻¹ z.
- ``cholesky`` (M positive definite only; an independent brute-force check): M = L Lᵀ, eigh
  of L⁻¹ K L⁻ᵀ, x = L⁻ᵀ y. Rigid-body criterion: the n_r eigenvalues smallest in |λ| are the
  rigid modes; ``rigid_ok`` requires them ≤ ``rigid_tol`` (1e-8) × the largest elastic λ and
  the smallest elastic λ above that.

Spectrum of M (for the flags): with C = Q R_c (thin QR, Q of k = min(N_e, n_r) orthonormal
columns), the eigenvalues of M are 1 (multiplicity N_e − k, on the complement of range(C))
and those of the small [[1_k, R_c], [R_cᵀ, M_ARO]], so the count of negative eigenvalues and
the smallest one cost a (k + n_r)-sized eigvalsh per angle, not an N-sized one.

Roots with λ < 0 are returned as imaginary frequencies ω = i·√|λ| and flagged ``unstable``
(never abs(), never NaN or 0). Mode vectors are scaled to |xᵀ M x| = 1. Every root is
verified by its residual ‖K x − λ M x‖ / ((‖K‖ + |λ| ‖M‖) ‖x‖) (Frobenius norms), accepted up to
``EIGEN_RESIDUAL_LIMIT``. M and K must be finite and M symmetric (to ``SYMMETRY_RTOL``), else
FreeFreeInputError names the matrix and the reason.
"""

import functools
from dataclasses import dataclass

import numpy as np
from threadpoolctl import ThreadpoolController

from brm_dyn.errors import FreeFreeInputError, check

DEFAULT_N_ALPHA = 181
MAX_ALPHA_POINTS = 3601  # 0.05° steps on [0, π]; each angle holds an N × N eigenproblem
RIGID_TOL = 1e-8
SYMMETRY_RTOL = 1e-12  # Eq 24's M is symmetric by construction; eigh would read one triangle only
OMEGA_MAX = 1e100  # rad/s; ω² must stay finite (any structure is below 1e7)
METHODS = ("condensed", "cholesky")


@functools.lru_cache(maxsize=1)
def _blas_controller() -> ThreadpoolController:
    """The process's BLAS libraries, found once (threadpool_limits scans /proc/self/maps at every
    call: 2–20 ms, more than a small batched solve)."""
    return ThreadpoolController()


def default_alpha_grid(n: int = DEFAULT_N_ALPHA) -> np.ndarray:
    """The thesis's family of joint angles α ∈ [0, π] (rad), ``n`` points (an integer
    1..:data:`MAX_ALPHA_POINTS`; 1 is α = 0 alone), else FreeFreeInputError."""
    check(isinstance(n, int) and not isinstance(n, bool) and 1 <= n <= MAX_ALPHA_POINTS, FreeFreeInputError,
          "n_alpha", n, f"an integer 1..{MAX_ALPHA_POINTS}")
    return np.linspace(0.0, np.pi, n)


def assemble_free_free(omega_tau, omega_rho, M_AEO_tau, M_AEO_rho, M_ARO):
    """Eq 24's M and K.

    Parameters
    ----------
    omega_tau, omega_rho : cantilever ω of each body (rad/s), shape (n_b,).
    M_AEO_tau, M_AEO_rho : couplings about B* in {B}, (n_b, n_r) or (n_α, n_b, n_r).
    M_ARO : rigid block about B* in {B}, (n_r, n_r) or (n_α, n_r, n_r) (kg, kg·m, kg·m²).

    Returns
    -------
    (M, K), each (n_α, N, N) with N = n_τ + n_ρ + n_r: modal coordinates first, the n_r rigid
    DOF at B* last."""
    w = {}
    for name, om in (("omega_tau", omega_tau), ("omega_rho", omega_rho)):
        om = np.asarray(om, dtype=float)
        check(om.ndim == 1 and np.all(np.isfinite(om)) and np.all(om > 0) and np.all(om <= OMEGA_MAX),
              FreeFreeInputError, name, om.tolist() if om.ndim == 1 else om.shape,
              f"a 1-D array of 0 < ω ≤ {OMEGA_MAX:g} (rad/s)")
        w[name] = om
    m_aro = np.asarray(M_ARO, dtype=float)
    m_aro = m_aro[None] if m_aro.ndim == 2 else m_aro
    check(m_aro.ndim == 3 and m_aro.shape[1] == m_aro.shape[2] and np.all(np.isfinite(m_aro)),
          FreeFreeInputError, "M_ARO (shape)", m_aro.shape, "finite (n_r, n_r) or (n_α, n_r, n_r)")
    n_r = m_aro.shape[-1]
    blocks = []
    for name, c, om in (("M_AEO_tau", M_AEO_tau, w["omega_tau"]), ("M_AEO_rho", M_AEO_rho, w["omega_rho"])):
        c = np.asarray(c, dtype=float)
        c = c[None] if c.ndim == 2 else c
        check(c.ndim == 3 and c.shape[1:] == (om.size, n_r) and np.all(np.isfinite(c)),
              FreeFreeInputError, f"{name} (shape)", c.shape,
              f"finite ({om.size}, {n_r}) or (n_α, {om.size}, {n_r})")
        blocks.append(c)
    n_alpha = max(m_aro.shape[0], blocks[0].shape[0], blocks[1].shape[0])
    for name, a in (("M_ARO", m_aro), ("M_AEO_tau", blocks[0]), ("M_AEO_rho", blocks[1])):
        check(a.shape[0] in (1, n_alpha), FreeFreeInputError, f"{name} (n_α)", a.shape[0],
              f"1 or {n_alpha}")
    n_t, n_p = w["omega_tau"].size, w["omega_rho"].size
    n_e = n_t + n_p
    N = n_e + n_r
    M = np.zeros((n_alpha, N, N))
    M[:, :n_e, :n_e] = np.eye(n_e)
    M[:, :n_t, n_e:] = blocks[0]
    M[:, n_t:n_e, n_e:] = blocks[1]
    M[:, n_e:, :n_e] = np.swapaxes(M[:, :n_e, n_e:], -1, -2)
    M[:, n_e:, n_e:] = m_aro
    K = np.zeros((n_alpha, N, N))
    K[:, np.arange(n_e), np.arange(n_e)] = np.concatenate([w["omega_tau"], w["omega_rho"]]) ** 2
    return M, K


@dataclass(frozen=True)
class FreeFreeResult:
    """Eq 25 roots at every angle. Elastic arrays are (n_α, N_e) sorted by λ ascending (the
    unstable λ < 0 first); ``modes`` (n_α, N, N_e) with |xᵀMx| = 1; rigid arrays separate."""

    alpha_rad: np.ndarray  # (n_α,)
    n_rigid: int
    eigenvalues: np.ndarray  # (n_α, N_e) λ = ω² (1/s²), real
    omega_rad_s: np.ndarray  # (n_α, N_e) complex: √λ, or i·√|λ| for λ < 0
    modes: np.ndarray | None  # (n_α, N, N_e); None when solved with modes=False
    rigid_eigenvalues: np.ndarray  # (n_α, n_rigid)
    rigid_modes: np.ndarray | None  # (n_α, N, n_rigid); None when solved with modes=False
    unstable: np.ndarray  # (n_α, N_e) bool, λ < 0
    m_positive_definite: np.ndarray  # (n_α,) bool
    n_negative_m_eigenvalues: np.ndarray  # (n_α,) int
    min_m_eigenvalue: np.ndarray  # (n_α,)
    method: np.ndarray  # (n_α,) "cholesky" | "condensed"
    rigid_ok: np.ndarray  # (n_α,) bool (criterion in the module docstring)
    max_residual: np.ndarray | None  # (n_α,); None when solved with modes=False

    @property
    def frequencies_hz(self) -> np.ndarray:
        """(n_α, N_e) complex, ω / 2π (Hz); imaginary where ``unstable``."""
        return self.omega_rad_s / (2.0 * np.pi)

    @property
    def n_unstable(self) -> np.ndarray:
        return self.unstable.sum(axis=1)

    def real_omega_rad_s(self) -> np.ndarray:
        """(n_α, N_e) real ω (rad/s); raises if any root is imaginary (use ``omega_rad_s``)."""
        check(not self.unstable.any(), FreeFreeInputError, "unstable roots",
              int(self.unstable.sum()), "0 (M indefinite gives imaginary ω; see omega_rad_s)")
        return self.omega_rad_s.real.copy()


def _residuals(M, K, lam, X):
    """Per angle, max over modes of ‖K x − λ M x‖ / ((‖K‖ + |λ| ‖M‖) ‖x‖)."""
    r = K @ X - lam[:, None, :] * (M @ X)
    nk = np.linalg.norm(K, axis=(1, 2))[:, None]
    nm = np.linalg.norm(M, axis=(1, 2))[:, None]
    den = (nk + np.abs(lam) * nm) * np.linalg.norm(X, axis=1)
    return np.max(np.linalg.norm(r, axis=1) / den, axis=1)


def _cholesky(M, K, n_r, rigid_tol):
    L = np.linalg.cholesky(M)
    Li = np.linalg.inv(L)
    A = Li @ K @ np.swapaxes(Li, -1, -2)
    w, Y = np.linalg.eigh(0.5 * (A + np.swapaxes(A, -1, -2)))
    X = np.swapaxes(Li, -1, -2) @ Y
    order = np.argsort(np.abs(w), axis=1, kind="stable")  # rigid = the n_r smallest |λ|
    rig, ela = order[:, :n_r], np.sort(order[:, n_r:], axis=1)
    lam_r = np.take_along_axis(w, rig, axis=1)
    lam_e = np.take_along_axis(w, ela, axis=1)
    scale = np.max(np.abs(lam_e), axis=1)
    ok = (np.max(np.abs(lam_r), axis=1) <= rigid_tol * scale) & (np.min(lam_e, axis=1) > rigid_tol * scale)
    return (lam_e, np.take_along_axis(X, ela[:, None, :], axis=2),
            lam_r, np.take_along_axis(X, rig[:, None, :], axis=2), ok)


def _m_spectrum(C, M_rr):
    """Eigenvalues of M = [[1, C], [Cᵀ, M_rr]] (n_α, N) ascending, via the thin QR of C."""
    n_a, n_e, n_r = C.shape
    _, Rc = np.linalg.qr(C)  # (n_α, k, n_r)
    k = Rc.shape[1]
    small = np.zeros((n_a, k + n_r, k + n_r))
    small[:, :k, :k] = np.eye(k)
    small[:, :k, k:] = Rc
    small[:, k:, :k] = np.swapaxes(Rc, -1, -2)
    small[:, k:, k:] = M_rr
    return np.sort(np.concatenate([np.linalg.eigvalsh(small), np.ones((n_a, n_e - k))], axis=1), axis=1)


def _condensed(M, w, n_r, modes=True):
    n_e = M.shape[-1] - n_r
    C, M_rr = M[:, :n_e, n_e:], M[:, n_e:, n_e:]
    D = np.linalg.solve(M_rr, np.swapaxes(C, -1, -2))  # M_ARO⁻¹ Cᵀ  (n_α, n_r, n_e)
    S = np.eye(n_e) - C @ D
    B = S / (w[:, :, None] * w[:, None, :])
    B = 0.5 * (B + np.swapaxes(B, -1, -2))
    mu, Z = np.linalg.eigh(B) if modes else (np.linalg.eigvalsh(B), None)
    tiny = np.finfo(float).eps * n_e * np.max(np.abs(mu), axis=1, keepdims=True)
    check(bool(np.all(np.abs(mu) > tiny)), FreeFreeInputError, "Schur complement S (Eq 24)",
          "singular at some α", "S = 1 − C M_ARO⁻¹ Cᵀ nonsingular (λ finite)")
    lam_r = np.zeros(M.shape[:1] + (n_r,))
    ok = np.ones(M.shape[0], dtype=bool)
    if not modes:
        return np.sort(1.0 / mu, axis=1), None, lam_r, None, ok
    q = Z / w[:, :, None]
    X = np.concatenate([q, -D @ q], axis=1) / np.sqrt(np.abs(mu))[:, None, :]
    lam = 1.0 / mu
    order = np.argsort(lam, axis=1)
    d, V = np.linalg.eigh(M_rr)
    Xr = np.zeros(M.shape[:1] + (M.shape[-1], n_r))
    Xr[:, n_e:, :] = V / np.sqrt(np.abs(d))[:, None, :]
    return (np.take_along_axis(lam, order, axis=1), np.take_along_axis(X, order[:, None, :], axis=2),
            lam_r, Xr, ok)


def free_free_eigen(M, K, n_rigid: int, alpha, *, method: str = "condensed", modes: bool = True,
                    rigid_tol: float = RIGID_TOL) -> FreeFreeResult:
    """Eq 25, K x = λ M x, at every angle.

    Parameters
    ----------
    M, K : stacks (n_α, N, N) of Eq 24 (:func:`assemble_free_free`), whose last ``n_rigid``
        DOF are the rigid DOF at B*.
    n_rigid : 6 (translations and rotations at B*) or 3 (rotations only).
    alpha : the angles (rad), (n_α,), labels only.
    method : "condensed" (any M) or "cholesky" (positive definite M only); module docstring.
    modes : False (condensed only) skips the mode vectors and hence the residual check
        (``modes``, ``rigid_modes`` and ``max_residual`` are then None), for sweeps.
    rigid_tol : relative size below which an eigenvalue counts as a rigid-body zero.

    Returns
    -------
    FreeFreeResult: elastic λ = ω² (1/s²) ascending and ω (rad/s, complex: imaginary for λ < 0),
    the rigid roots apart, and the per-angle flags (M definite, rigid modes found, residual)."""
    M = np.asarray(M, dtype=float)
    K = np.asarray(K, dtype=float)
    check(M.ndim == 3 and M.shape[1] == M.shape[2] and K.shape == M.shape, FreeFreeInputError,
          "M, K (shape)", (M.shape, K.shape), "equal shapes (n_α, N, N)")
    N = M.shape[-1]
    alpha = np.asarray(alpha, dtype=float)
    check(alpha.shape == (M.shape[0],), FreeFreeInputError, "alpha (shape)", alpha.shape, f"({M.shape[0]},)")
    check(isinstance(n_rigid, int) and 1 <= n_rigid < N, FreeFreeInputError, "n_rigid", n_rigid,
          f"an integer in [1, {N - 1}]")
    check(method in METHODS, FreeFreeInputError, "method", method, f"one of {METHODS}")
    check(modes or method == "condensed", FreeFreeInputError, "modes", modes,
          "True with method='cholesky'")
    n_e = N - n_rigid
    for name, a in (("M", M), ("K", K)):
        bad = ~np.isfinite(a)
        check(not bad.any(), FreeFreeInputError, f"{name} (values)",
              f"{int(bad.sum())} NaN/Inf entries, first at {tuple(int(i) for i in np.argwhere(bad)[0])}" if bad.any() else "",
              "finite numbers")
    scale = float(np.max(np.abs(M))) if M.size else 0.0
    asym = float(np.max(np.abs(M - np.swapaxes(M, -1, -2)))) if M.size else 0.0
    check(asym <= SYMMETRY_RTOL * scale, FreeFreeInputError, "M (symmetry)",
          f"max |M − Mᵀ| = {asym:.3g} = {asym / scale if scale else 0.0:.3g}·max|M|",
          f"symmetric to {SYMMETRY_RTOL:g}·max|M| (Eq 24; a solver would silently use one triangle)")
    k_diag = np.diagonal(K, axis1=1, axis2=2)
    check(np.array_equal(K, k_diag[:, :, None] * np.eye(N)) and np.all(k_diag[:, n_e:] == 0)
          and np.all(k_diag[:, :n_e] > 0), FreeFreeInputError, "K (structure)",
          "not diag(ω², 0)", f"Eq 24: diagonal, ω² > 0 on the first {n_e} DOF, 0 on the last {n_rigid}")
    check(np.allclose(M[:, :n_e, :n_e], np.eye(n_e), rtol=0.0, atol=1e-12), FreeFreeInputError,
          f"M[:, :{n_e}, :{n_e}]", "not the identity", "identity (unit modal mass, Eq 12)")
    # Batched LAPACK on small matrices runs fastest on one BLAS thread: eigh of 181 angles of
    # 80 × 80, 0.44 s against 5.8 s on two threads of a busy 2-core machine (numpy's OpenBLAS).
    with _blas_controller().limit(limits=1, user_api="blas"):
        m_eig = _m_spectrum(M[:, :n_e, n_e:], M[:, n_e:, n_e:])
        spd = m_eig[:, 0] > N * np.finfo(float).eps * np.max(np.abs(m_eig), axis=1)
        if method == "cholesky":
            check(bool(spd.all()), FreeFreeInputError, "method", method,
                  f"'condensed': M is not positive definite at {int((~spd).sum())} angles")
            lam, X, lam_r, Xr, ok = _cholesky(M, K, n_rigid, rigid_tol)
        else:
            lam, X, lam_r, Xr, ok = _condensed(M, np.sqrt(k_diag[:, :n_e]), n_rigid, modes)
    residual = np.maximum(_residuals(M, K, lam, X), _residuals(M, K, lam_r, Xr)) if modes else None
    omega = np.where(lam >= 0, np.sqrt(np.abs(lam)) + 0j, 1j * np.sqrt(np.abs(lam)))
    return FreeFreeResult(alpha, n_rigid, lam, omega, X, lam_r, Xr, lam < 0, spd,
                          (m_eig < 0).sum(axis=1), m_eig[:, 0],
                          np.full(M.shape[0], method), ok, residual)


EIGEN_RESIDUAL_LIMIT = 1e-8  # relative residual of every root (module doc) for a solve to count


@dataclass(frozen=True)
class DampedRoots:
    """Damped free-free roots s = −ζ ω_n ± i ω_n √(1 − ζ²) over α, one row per angle, the
    elastic roots with Im s > 0 sorted by ω_n (the 2 n_rigid zero roots of the rigid DOF left out).

    alpha_rad : (n_α,) rad. natural_hz : (n_α, n_e) ω_n/2π = |s|/2π (Hz). damped_hz : Im s/2π (Hz).
    zeta : (n_α, n_e) −Re s/|s| (dimensionless). damping_ratio : the modal ζ put on every body mode."""

    alpha_rad: np.ndarray
    natural_hz: np.ndarray
    damped_hz: np.ndarray
    zeta: np.ndarray
    damping_ratio: float


def damped_free_free_roots(M, K, n_rigid: int, alpha, damping_ratio: float) -> DampedRoots:
    """Eq 24 with modal damping: M ẍ + C ẋ + K x = 0, C = diag(2ζω) on the modal coordinates (the
    Craig–Bampton damping diag(0, 2ζω) of each body, ω the cantilever ω on K's diagonal) and 0 on the
    ``n_rigid`` rigid DOF at B*, solved as the first-order pencil [[0, I], [−M⁻¹K, −M⁻¹C]] at each
    angle.

    Parameters
    ----------
    M, K : Eq 24 stacks (n_α, N, N) as for :func:`free_free_eigen`; K's modal block is diagonal (ω²).
    n_rigid : 6 or 3, the rigid DOF last. alpha : (n_α,) rad, labels only.
    damping_ratio : ζ ≥ 0 on every body mode (dimensionless), < 1.

    Returns
    -------
    :class:`DampedRoots`."""
    M, K = np.asarray(M, dtype=float), np.asarray(K, dtype=float)
    check(M.ndim == 3 and M.shape == K.shape and M.shape[1] == M.shape[2], FreeFreeInputError, "M, K (shape)",
          (M.shape, K.shape), "equal shapes (n_α, N, N)")
    check(np.isfinite(damping_ratio) and 0.0 <= damping_ratio < 1.0, FreeFreeInputError, "damping_ratio",
          damping_ratio, "a modal ζ, 0 <= ζ < 1")
    n_a, N = M.shape[0], M.shape[1]
    check(isinstance(n_rigid, int) and 1 <= n_rigid < N, FreeFreeInputError, "n_rigid", n_rigid,
          f"an integer in [1, {N - 1}]")
    n_e = N - n_rigid
    C = np.zeros_like(K)
    idx = np.arange(n_e)
    C[:, idx, idx] = 2.0 * damping_ratio * np.sqrt(K[:, idx, idx])
    A = np.zeros((n_a, 2 * N, 2 * N))
    A[:, :N, N:] = np.eye(N)
    A[:, N:, :N] = -np.linalg.solve(M, K)
    A[:, N:, N:] = -np.linalg.solve(M, C)
    s = np.linalg.eigvals(A)
    # the rigid DOF's 2 n_rigid zero roots are the smallest |s|; of the rest keep Im s > 0, by |s|
    s = np.take_along_axis(s, np.argsort(np.abs(s), axis=1), axis=1)[:, 2 * n_rigid:]
    upper = np.take_along_axis(s, np.argsort(-s.imag, axis=1, kind="stable"), axis=1)[:, :n_e]
    upper = np.take_along_axis(upper, np.argsort(np.abs(upper), axis=1), axis=1)
    wn = np.abs(upper)
    return DampedRoots(np.asarray(alpha, float), wn / (2 * np.pi), upper.imag / (2 * np.pi), -upper.real / wn,
                       float(damping_ratio))


def self_checks(result: FreeFreeResult) -> list[dict]:
    """The free-free solve's self-checks: {check, value, limit, passed} for the rigid modes
    found at every angle (value = angles where not) and the largest relative eigen residual."""
    n_bad = int((~result.rigid_ok).sum())
    res = float(np.max(result.max_residual))
    return [{"check": "rigid_modes_found_at_every_alpha", "value": n_bad, "limit": 1, "passed": n_bad == 0},
            {"check": "eigen_residual_max_rel", "value": res, "limit": EIGEN_RESIDUAL_LIMIT,
             "passed": res < EIGEN_RESIDUAL_LIMIT}]
