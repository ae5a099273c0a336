"""The factorization paths of the cantilever solve agree (PARDISO and CHOLMOD where installed,
SuperLU with the symmetric minimum-degree ordering, SuperLU's default ordering, dense LAPACK)."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fem import solver
from fem.attachment import BaseRegion, partition
from fem.body import transmitter
from fem.checks import self_checks
from fem.errors import SolverError
from fem.model import build_model
from fem.modes import cantilever_modes
from modal_data import degenerate_groups
from modal_data.mac import PAIR_RTOL
from tests.fixtures.threads import env_without_thread_counts

METHODS = solver.available_methods()
PAIR_WINDOW = (1.0 + PAIR_RTOL) ** 2 - 1.0  # the pair window on λ = ω², as fem.assembled and fem.modes use it


@pytest.fixture(scope="module")
def blocks():
    p = partition(build_model(transmitter(), "shell", "coarse"), BaseRegion())
    return p.K_II, p.M_II


@pytest.fixture(scope="module")
def dense(blocks):
    return solver.lowest_modes(*blocks, 8, dense=True)


@pytest.mark.parametrize("method", METHODS)
def test_methods_agree_with_dense(blocks, dense, method):
    k, m = blocks
    lam, phi = solver.lowest_modes(k, m, 8, factor=solver.factorize(k, method))
    assert np.allclose(lam, dense[0], rtol=1e-10)
    assert np.allclose(phi.T @ (m @ phi), np.eye(8), atol=1e-10)
    kphi = k @ phi  # the eigen residual 10× inside the self-checks' 1e-8 (fem.checks.RESIDUAL_TOL)
    assert np.all(np.linalg.norm(kphi - (m @ phi) * lam, axis=0) <= 1e-9 * np.linalg.norm(kphi, axis=0))
    x = np.linspace(0.0, 1.0, k.shape[0])
    assert np.allclose(k @ solver.factorize(k, method).solve(x), x, rtol=1e-8, atol=1e-10 * np.abs(x).max())


@pytest.mark.parametrize("method", METHODS)
def test_repeatable(blocks, method):
    a = solver.lowest_modes(*blocks, 6, factor=solver.factorize(blocks[0], method))
    b = solver.lowest_modes(*blocks, 6, factor=solver.factorize(blocks[0], method))
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_repeatable_with_the_thread_pools_at_the_machine_s_count():
    """Under -n each test worker runs its pools on one thread (tests/conftest.py); here a fresh
    process with the machine's counts (no *_NUM_THREADS): every method's two solves of the coarse
    solid bit-identical, and equal to its one-thread solve to round-off."""
    import json
    import textwrap

    script = textwrap.dedent("""
        import json
        import numpy as np
        from threadpoolctl import threadpool_limits
        from fem import solver
        from fem.body import transmitter
        from fem.model import build_model
        from fem.modes import cantilever_modes

        model = build_model(transmitter(), "solid", "coarse")
        out = {}
        for method in solver.available_methods():
            a, b = (cantilever_modes(model, n_modes=6, factor_method=method) for _ in range(2))
            with threadpool_limits(limits=1):
                c = cantilever_modes(model, n_modes=6, factor_method=method)
            out[method] = [bool(np.array_equal(a.omega2, b.omega2) and np.array_equal(a.M_AE, b.M_AE)),
                           float(np.abs(c.omega2 / a.omega2 - 1).max())]
        print(json.dumps(out))
    """)
    env = env_without_thread_counts()
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    for method, (repeated, one_thread_rel) in json.loads(r.stdout).items():
        assert repeated, method
        assert one_thread_rel < 1e-10, (method, one_thread_rel)


def test_unknown_method(blocks):
    with pytest.raises(ValueError, match="factorization method"):
        solver.factorize(blocks[0], "magic")


@pytest.mark.parametrize("method", sorted(solver.OPTIONAL))
def test_missing_fast_path_is_a_clear_error(blocks, method, monkeypatch):
    monkeypatch.setattr(solver, "available_methods", lambda: ["superlu-mmd", "superlu-colamd"])
    with pytest.raises(ValueError, match=f"factorization method = '{method}' needs .*allowed here: auto, superlu-mmd"):
        solver.factorize(blocks[0], method)


@pytest.mark.parametrize("method", [m for m in METHODS if m in ("pardiso", "cholmod")])
@pytest.mark.parametrize("dofs_per_node", [1, 6])
def test_half_solves(blocks, method, dofs_per_node):
    """forward = L⁻¹ P, backward = Pᵀ L⁻ᵀ: backward ∘ forward = K⁻¹, and C = forward M backward
    is symmetric — whether the ordering is of the DOF graph or of the node graph."""
    k, m = blocks
    f = solver.factorize(k, method, dofs_per_node)
    b = np.random.default_rng(2).standard_normal((k.shape[0], 3))
    x = f.solve(b)
    assert np.linalg.norm(k @ x - b) / np.linalg.norm(b) < 1e-10
    assert np.allclose(f.backward(f.forward(b)), x, rtol=0, atol=1e-12 * np.abs(x).max())
    c = f.forward(m @ f.backward(b))
    assert np.allclose(b.T @ c, c.T @ b, rtol=1e-12, atol=0)


@pytest.mark.parametrize("max_dim", [None, 40])
def test_block_lanczos_pairs_and_restart(max_dim):
    # Exactly degenerate pairs among the wanted and at the cut (as on the axisymmetric tube);
    # max_dim = 40 forces thick restarts, None runs unrestarted; n = 600 > max_dim either way.
    rng = np.random.default_rng(3)
    lam = np.repeat(1.0 + np.arange(300.0), 2)
    q = np.linalg.qr(rng.standard_normal((600, 600)))[0]
    a = (q / lam) @ q.T
    mu, z = solver._block_lanczos(lambda x: a @ x, 600, 7, block=4, max_dim=max_dim)
    assert np.allclose(mu, 1.0 / lam[:7], rtol=1e-12)
    assert np.allclose(z.T @ z, np.eye(7), atol=1e-12)
    assert np.all(np.linalg.norm(a @ z - z * mu, axis=0) <= solver.BLOCK_TOL * mu)
    # asked to keep groups whole, it also returns the partner of the pair cut at 7, converged
    mu, z = solver._block_lanczos(lambda x: a @ x, 600, 7, block=4, max_dim=max_dim, group_rtol=1e-9)
    assert mu.size == 8 and np.allclose(mu, 1.0 / lam[:8], rtol=1e-12)
    assert np.all(np.linalg.norm(a @ z - z * mu, axis=0) <= solver.BLOCK_TOL * mu)
    # with the images of a linear map T kept beside the basis (through the restarts), T z
    # itself, the same run otherwise
    t = rng.standard_normal((600, 600))
    mu_t, tz = solver._block_lanczos(lambda x: (a @ x, t @ x), 600, 7, block=4, max_dim=max_dim, group_rtol=1e-9,
                                     images=True)
    assert np.array_equal(mu_t, mu) and np.allclose(tz, t @ z, rtol=0, atol=1e-12 * np.abs(t @ z).max())


def _pencil(rng, lam):
    """(K, M): a dense SPD pencil with eigenvalues ``lam`` and an M far from the identity."""
    n = lam.size
    m = rng.standard_normal((n, n))
    m = m @ m.T / n + np.diag(rng.uniform(0.1, 10.0, n))
    x = np.linalg.solve(np.linalg.cholesky(m).T, np.linalg.qr(rng.standard_normal((n, n)))[0])  # Xᵀ M X = I
    mx = m @ x
    return (mx * lam) @ mx.T, m


@pytest.fixture
def one_blas_thread():
    """BLAS at one thread, as lowest_modes runs the Lanczos phase (small dense products on a
    loaded 2-core machine otherwise wait for their thread pool)."""
    with solver.one_blas_thread()():
        yield


@pytest.mark.parametrize("max_dim", [None, 40])
def test_block_lanczos_in_the_m_inner_product(max_dim, one_blas_thread):
    """S = K⁻¹ M, self-adjoint in ⟨x, y⟩_M (apply: the M-image of a block → K⁻¹ of it): the
    eigenpairs of K φ = λ M φ, M-orthonormal, both copies of each exact pair, the partner of a
    pair cut at 7 when asked to keep groups, each M-norm Ritz residual within the tolerance."""
    rng = np.random.default_rng(4)
    lam = np.repeat(1.0 + np.arange(150.0), 2)
    k, m = _pencil(rng, lam)
    k_inv = np.linalg.inv(k)
    for group_rtol, count in ((0.0, 7), (1e-9, 8)):
        mu, z = solver._block_lanczos(lambda bx: k_inv @ bx, 300, 7, block=4, max_dim=max_dim,
                                      group_rtol=group_rtol, tol=solver.BLOCK_TOL_M, inner=lambda x: m @ x)
        assert mu.size == count and np.allclose(mu, 1.0 / lam[:count], rtol=1e-12)
        assert np.allclose(z.T @ m @ z, np.eye(count), atol=1e-12)
        r = k_inv @ (m @ z) - z * mu
        assert np.all(np.sqrt(np.einsum("ik,ik->k", r, m @ r)) <= solver.BLOCK_TOL_M * mu)
        assert np.allclose(k @ z, m @ z / mu, rtol=0, atol=1e-9 * np.abs(k @ z).max())


def test_block_lanczos_m_inner_product_dense_branch(one_blas_thread):
    rng = np.random.default_rng(6)
    k, m = _pencil(rng, 1.0 + np.arange(20.0))
    mu, z = solver._block_lanczos(lambda bx: np.linalg.solve(k, bx), 20, 3, inner=lambda x: m @ x)
    assert np.allclose(mu, [1.0, 0.5, 1.0 / 3.0], rtol=1e-12) and np.allclose(z.T @ m @ z, np.eye(3), atol=1e-12)


@pytest.fixture(scope="module")
def shell_default():
    p = partition(build_model(transmitter(), "shell", "default"), BaseRegion())
    return p.K_II, p.M_II, solver.factorize(p.K_II, "superlu-nd", 6)


def test_lu_block_lanczos_is_the_arpack_solve(shell_default, monkeypatch):
    """The SuperLU path's block Lanczos (on S = K⁻¹M) against ARPACK's shift-invert on the same
    factor (the path it replaced, now its fallback), 20 modes of the default shell (3 072 DOF)
    with the run's group window: the same roots to 1e-11, the same mode spaces (group MAC = 1
    to 1e-9, both copies of every pair), Φᵀ M Φ = I, eigen residuals 100× inside the
    self-checks' 1e-8, and the pair cut at 20 returned whole."""
    k, m, f = shell_default
    new = solver.lowest_modes(k, m, 20, factor=f, group_rtol=PAIR_WINDOW)
    monkeypatch.setattr(solver, "BLOCK_MAX_STEPS", 0)
    old = solver.lowest_modes(k, m, 20, factor=f, group_rtol=PAIR_WINDOW)
    assert new[0].size == old[0].size == 21  # modes 20 and 21 are a pair
    np.testing.assert_allclose(new[0], old[0], rtol=1e-11, atol=0)
    lam, phi = new
    assert np.abs(phi.T @ (m @ phi) - np.eye(lam.size)).max() < 1e-12
    kphi = k @ phi
    assert np.all(np.linalg.norm(kphi - (m @ phi) * lam, axis=0) <= 1e-10 * np.linalg.norm(kphi, axis=0))
    groups = degenerate_groups(np.sqrt(lam))
    assert sum(len(g) == 2 for g in groups) >= 6
    cross = (old[1].T @ (m @ phi)) ** 2
    np.testing.assert_allclose(np.concatenate([cross[np.ix_(g, g)].sum(axis=1) for g in groups]), 1.0, atol=1e-9)


def test_group_window_excludes_a_close_but_distinct_mode():
    """A mode 1e-3 above the wanted one is not its partner at group_rtol 1e-6, and the solve
    stops once the residual bound separates it (it need not converge)."""
    rng = np.random.default_rng(5)
    lam = np.r_[1.0, 2.0, 2.002, 3.0 + np.arange(297.0)]
    q = np.linalg.qr(rng.standard_normal((300, 300)))[0]
    a = (q / lam) @ q.T
    mu, _ = solver._block_lanczos(lambda x: a @ x, 300, 2, block=2, max_dim=60, group_rtol=1e-6)
    assert np.allclose(mu, [1.0, 0.5], rtol=1e-12)


@pytest.mark.parametrize("method", METHODS + ["dense"])
def test_lowest_modes_keeps_a_cut_pair_whole(blocks, method):
    """The coarse shell's 4th and 5th modes are a pair (33.29 Hz): asked for 4 with a group
    window, the solve returns both copies; without one, exactly 4."""
    k, m = blocks
    ref = solver.lowest_modes(k, m, 8, dense=True)[0]
    assert abs(ref[4] / ref[3] - 1) < 1e-9 and abs(ref[5] / ref[4] - 1) > 1e-3  # (the premise)
    how = {"dense": True} if method == "dense" else {"factor": solver.factorize(k, method)}
    lam, phi = solver.lowest_modes(k, m, 4, group_rtol=1e-6, **how)
    assert lam.size == 5 and np.allclose(lam, ref[:5], rtol=1e-10)
    assert np.allclose(phi.T @ (m @ phi), np.eye(5), atol=1e-10)
    assert solver.lowest_modes(k, m, 4, **how)[0].size == 4
    assert solver.lowest_modes(k, m, 3, group_rtol=1e-6, **how)[0].size == 3


def test_block_lanczos_dense_branch():
    a = np.diag(1.0 / (1.0 + np.arange(20.0)))
    mu, z = solver._block_lanczos(lambda x: a @ x, 20, 3)
    assert np.allclose(mu, [1.0, 0.5, 1.0 / 3.0], rtol=1e-14) and np.allclose(np.abs(z), np.eye(20)[:, :3])
    t = np.arange(400.0).reshape(20, 20)
    mu_t, tz = solver._block_lanczos(lambda x: (a @ x, t @ x), 20, 3, images=True)
    assert np.array_equal(mu_t, mu) and np.allclose(tz, t @ z, rtol=1e-14)


def test_block_lanczos_gives_up_instead_of_hanging(blocks, dense, monkeypatch):
    """A block Lanczos that cannot reach its tolerance raises after max_steps, and lowest_modes
    then falls back to ARPACK on the same operator, with the same answer."""
    d = 1.0 / (1.0 + np.arange(400.0))
    with pytest.raises(solver._NotConverged):
        solver._block_lanczos(lambda x: d[:, None] * x, 400, 3, block=2, tol=0.0, max_dim=20, max_steps=5)
    monkeypatch.setattr(solver, "BLOCK_MAX_STEPS", 1)
    for method in METHODS:
        lam, _ = solver.lowest_modes(*blocks, 8, factor=solver.factorize(blocks[0], method))
        assert np.allclose(lam, dense[0], rtol=1e-10)


def _fresh_python(code: str) -> str:
    """stdout of ``code`` in a new interpreter that imports this worktree's packages."""
    env = {**os.environ, "PYTHONPATH": str(Path(solver.__file__).resolve().parents[1])}
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                          env=env).stdout


def test_no_library_probe_at_import():
    """Importing the FE stage loads neither MKL nor CHOLMOD: both are looked for on first use."""
    out = _fresh_python("import sys, fem.model, fem.modes, fem.solver, fem.pardiso; "
                        "print(fem.pardiso._mkl.cache_info().currsize, fem.solver._cholmod.cache_info().currsize, "
                        "'sksparse' in sys.modules)")
    assert out.split() == ["0", "0", "False"]


def test_lu_path_takes_a_semidefinite_mass():
    """A small model with massless DOF (M only semidefinite) on an LU factor: the dense
    B-inner-product branch cannot use M as its metric, so the solve goes to ARPACK's
    shift-invert, which can, and returns the generalized problem's lowest roots."""
    import scipy.linalg as sla
    import scipy.sparse as sp

    n = 60
    k = sp.diags([-np.ones(n - 1), 2 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1], format="csc")
    mass = np.ones(n)
    mass[::3] = 0.0
    m = sp.diags(mass, format="csc")
    lam, phi = solver.lowest_modes(k, m, 3, factor=solver.factorize(k, "superlu-nd"))
    exact = sla.eigh(m.toarray(), k.toarray(), eigvals_only=True)[::-1][:3]  # μ = 1/λ, largest
    np.testing.assert_allclose(lam, 1.0 / exact, rtol=1e-10)
    np.testing.assert_allclose(phi.T @ (m @ phi), np.eye(3), atol=1e-10)


MIXED = pytest.mark.skipif("pardiso-mixed" not in METHODS, reason="MKL (libmkl_rt) not installed")


@pytest.fixture(scope="module")
def solid_both():
    """The coarse solid's cantilever modes with PARDISO in double and in mixed precision."""
    model = build_model(transmitter(), "solid", "coarse")
    return {m: cantilever_modes(model, n_modes=10, factor_method=m) for m in ("pardiso", "pardiso-mixed")}


@MIXED
def test_mixed_precision_meets_the_double_paths_bounds(solid_both):
    """pardiso-mixed: the frequencies within the Ritz bound of the double path (each Ritz value
    within BLOCK_TOL of an eigenvalue, relative), the same mode spaces, Φᵀ M Φ = I, the eigen
    residual 10× inside the self-checks' 1e-8, every self-check passed, and Φ_R by the refined
    solve equal to the double factor's."""
    double, mixed = solid_both["pardiso"], solid_both["pardiso-mixed"]
    assert mixed.factor_method == "pardiso-mixed" and mixed.n_modes == double.n_modes == 10
    assert np.allclose(mixed.omega2, double.omega2, rtol=2 * solver.BLOCK_TOL, atol=0)
    m_ii = double.part.M_II
    assert np.linalg.svd(double.phi_E.T @ (m_ii @ mixed.phi_E), compute_uv=False).min() > 1 - 1e-9
    checks = self_checks(mixed)
    assert all(c["passed"] for c in checks.values()), checks
    assert checks["eigen_residual_max_rel"]["value"] < 1e-9 and checks["orthonormality_max_abs"]["value"] < 1e-12
    assert np.allclose(mixed.phi_R, double.phi_R, rtol=0, atol=1e-10 * np.abs(double.phi_R).max())


@MIXED
def test_mixed_precision_factor_refines_its_solves_and_refuses_what_it_cannot(blocks, monkeypatch):
    k, m = blocks
    f = solver.factorize(k, "pardiso-mixed", dofs_per_node=6)
    assert f.forward is None and f.backward is None and f.single is not None  # no double half solves
    b = np.random.default_rng(5).standard_normal((k.shape[0], 2))
    assert np.linalg.norm(k @ f.solve(b) - b) / np.linalg.norm(b) < 1e-12  # single alone: ~1e-4
    assert np.linalg.norm(k @ f.single.solve(b) - b) / np.linalg.norm(b) > 1e-9
    monkeypatch.setattr(solver, "MIXED_MAX_STEPS", 1)
    with pytest.raises(SolverError, match="too ill-conditioned for a single-precision factor"):
        f.solve(b)
    monkeypatch.setattr(solver, "MIXED_MAX_STEPS", 0)
    with pytest.raises(SolverError, match="did not reach the double path's tolerance"):
        solver.lowest_modes(k, m, 6, factor=f)


@MIXED
def test_mixed_precision_refuses_a_matrix_too_ill_conditioned_for_single_precision():
    """An SPD matrix of condition ~1e10 (a grid Laplacian shifted to just below its lowest
    eigenvalue): single precision cannot factor it usefully, and pardiso-mixed says so (at the
    factorization or at the refined solve), naming the double path."""
    import scipy.sparse as sp

    n = 30
    t = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(n, n))
    lap = (sp.kron(sp.eye(n), t) + sp.kron(t, sp.eye(n))).tocsr()
    lowest = 8 * np.sin(np.pi / (2 * (n + 1))) ** 2  # the Laplacian's lowest eigenvalue (twice the 1-D one's)
    a = (lap - (1 - 1e-9) * lowest * sp.eye(n * n)).tocsr()
    with pytest.raises(SolverError, match="too ill-conditioned for a single-precision factor; use factorization method pardiso"):
        solver.factorize(a, "pardiso-mixed").solve(np.ones(n * n))
    x = solver.factorize(a, "pardiso").solve(np.ones(n * n))  # the double path still solves it
    assert np.linalg.norm(a @ x - 1.0) / np.sqrt(n * n) < 1e-4
