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
from fem.model import build_model

METHODS = solver.available_methods()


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
    x = np.linspace(0.0, 1.0, k.shape[0])
    assert np.allclose(k @ solver.factorize(k, method).solve(x), x, rtol=1e-8, atol=1e-10 * np.abs(x).max())


def test_repeatable(blocks):
    a = solver.lowest_modes(*blocks, 6)
    b = solver.lowest_modes(*blocks, 6)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_unknown_method(blocks):
    with pytest.raises(ValueError, match="factorization method"):
        solver.factorize(blocks[0], "magic")


@pytest.mark.parametrize("method", sorted(solver.OPTIONAL))
def test_missing_fast_path_is_a_clear_error(blocks, method, monkeypatch):
    monkeypatch.setattr(solver, "available_methods", lambda: ["superlu-mmd", "superlu-colamd"])
    with pytest.raises(ValueError, match=f"factorization method = '{method}' needs .*allowed here: auto, superlu-mmd"):
        solver.factorize(blocks[0], method)


@pytest.mark.parametrize("method", [m for m in METHODS if m in solver.OPTIONAL])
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


def test_group_window_excludes_a_close_but_distinct_mode():
    """A mode 1e-3 above the wanted one is not its partner at group_rtol 1e-6, and the solve
    stops once the residual bound separates it (it need not converge)."""
    rng = np.random.default_rng(5)
    lam = np.r_[1.0, 2.0, 2.002, 3.0 + np.arange(297.0)]
    q = np.linalg.qr(rng.standard_normal((300, 300)))[0]
    a = (q / lam) @ q.T
    mu, _ = solver._block_lanczos(lambda x: a @ x, 300, 2, block=2, max_dim=60, group_rtol=1e-6)
    assert np.allclose(mu, [1.0, 0.5], rtol=1e-12)


@pytest.mark.parametrize("dense", [False, True])
def test_lowest_modes_keeps_a_cut_pair_whole(blocks, dense):
    """The coarse shell's 4th and 5th modes are a pair (33.29 Hz): asked for 4 with a group
    window, the solve returns both copies; without one, exactly 4."""
    k, m = blocks
    ref = solver.lowest_modes(k, m, 8, dense=True)[0]
    assert abs(ref[4] / ref[3] - 1) < 1e-9 and abs(ref[5] / ref[4] - 1) > 1e-3  # (the premise)
    lam, phi = solver.lowest_modes(k, m, 4, dense=dense, group_rtol=1e-6)
    assert lam.size == 5 and np.allclose(lam, ref[:5], rtol=1e-10)
    assert np.allclose(phi.T @ (m @ phi), np.eye(5), atol=1e-10)
    assert solver.lowest_modes(k, m, 4, dense=dense)[0].size == 4
    assert solver.lowest_modes(k, m, 3, dense=dense, group_rtol=1e-6)[0].size == 3


def test_block_lanczos_dense_branch():
    a = np.diag(1.0 / (1.0 + np.arange(20.0)))
    mu, z = solver._block_lanczos(lambda x: a @ x, 20, 3)
    assert np.allclose(mu, [1.0, 0.5, 1.0 / 3.0], rtol=1e-14) and np.allclose(np.abs(z), np.eye(20)[:, :3])


def test_block_lanczos_gives_up_instead_of_hanging(blocks, dense, monkeypatch):
    """A block Lanczos that cannot reach its tolerance raises after max_steps, and lowest_modes
    then falls back to ARPACK on the same operator, with the same answer."""
    d = 1.0 / (1.0 + np.arange(400.0))
    with pytest.raises(solver._NotConverged):
        solver._block_lanczos(lambda x: d[:, None] * x, 400, 3, block=2, tol=0.0, max_dim=20, max_steps=5)
    if solver._cholmod() is None:
        pytest.skip("the block path needs CHOLMOD")
    monkeypatch.setattr(solver, "BLOCK_MAX_STEPS", 1)
    lam, _ = solver.lowest_modes(*blocks, 8)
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
