"""``auto`` where MKL is installed (fem.solver's ``pardiso-auto``): mixed precision from
MIXED_MIN_DOF rows up, ``pardiso`` below, and ``pardiso`` wherever single precision refuses, the
factorization used named in the result; the explicit ``pardiso`` and ``pardiso-mixed`` unchanged.
MIXED_MIN_DOF is lowered here so that the coarse meshes take the mixed path."""

import numpy as np
import pytest

from fem import solver
from fem.attachment import BaseRegion, ElasticPatch, SidePatch, partition
from fem.body import transmitter
from fem.checks import self_checks
from fem.model import build_model
from fem.modes import cantilever_modes

pytestmark = pytest.mark.skipif("pardiso-auto" not in solver.available_methods(), reason="MKL not installed")
# the soft corner of the attachment fit's range, which single precision cannot factor
SOFT_PATCH = ElasticPatch(SidePatch(1.0, 0.1, 10.0), 1e6)


@pytest.fixture
def auto(monkeypatch):
    """``auto`` as it resolves with MKL and no BRM_FACTORIZATION, mixed precision at any size."""
    monkeypatch.delenv("BRM_FACTORIZATION", raising=False)
    monkeypatch.setattr(solver, "MIXED_MIN_DOF", 0)


@pytest.fixture(scope="module")
def solid():
    return build_model(transmitter(), "solid", "coarse")


@pytest.fixture(scope="module")
def shell_blocks():
    p = partition(build_model(transmitter(), "shell", "coarse"), BaseRegion())
    return p.K_II, p.M_II


def test_auto_is_pardiso_auto_and_double_below_the_size(shell_blocks, monkeypatch):
    monkeypatch.delenv("BRM_FACTORIZATION", raising=False)
    assert solver.default_method() == "pardiso-auto" and solver.available_methods()[:3] == list(solver.PARDISO)
    assert shell_blocks[0].shape[0] < solver.MIXED_MIN_DOF
    f = solver.factorize(shell_blocks[0], "auto", 6)
    assert isinstance(f, solver.Factor) and f.method == "pardiso" and f.single is None


def test_auto_equals_pardiso_within_the_ritz_bound(solid, auto):
    """Mixed precision under auto: the frequencies within the double path's Ritz bound, the same
    mode spaces and constraint modes, every self-check passed, and the result naming it."""
    double = cantilever_modes(solid, n_modes=10, factor_method="pardiso")
    mixed = cantilever_modes(solid, n_modes=10)
    assert mixed.factor_method == "pardiso-mixed" and double.factor_method == "pardiso"
    assert np.allclose(mixed.omega2, double.omega2, rtol=2 * solver.BLOCK_TOL, atol=0)
    m_ii = double.part.M_II
    assert np.linalg.svd(double.phi_E.T @ (m_ii @ mixed.phi_E), compute_uv=False).min() > 1 - 1e-9
    assert np.allclose(mixed.phi_R, double.phi_R, rtol=0, atol=1e-10 * np.abs(double.phi_R).max())
    assert all(c["passed"] for c in self_checks(mixed).values())


def test_a_refused_factorization_falls_back_to_double_and_says_so(solid, auto):
    """The soft patch, on the attachment fit's path (auto's fill ordering of K reused): the
    single-precision factorization fails, auto factors in double and names it, with the same
    numbers as ``pardiso``; the explicit ``pardiso-mixed`` still refuses."""
    ordering = solver.fill_ordering(solid.K, "auto", solid.dofs_per_node)
    assert ordering[0] == "pardiso-auto"
    res = cantilever_modes(solid, SOFT_PATCH, 10, ordering=ordering)
    assert res.factor_method.startswith("pardiso (single precision refused: the single-precision factorization failed")
    double = cantilever_modes(solid, SOFT_PATCH, 10, factor_method="pardiso", ordering=("pardiso", ordering[1]))
    assert np.array_equal(res.omega2, double.omega2) and np.array_equal(res.phi_E, double.phi_E)
    with pytest.raises(solver.SinglePrecisionRefused, match="use factorization method pardiso"):
        cantilever_modes(solid, SOFT_PATCH, 10, factor_method="pardiso-mixed")


def test_a_refused_refinement_falls_back_to_double_and_says_so(shell_blocks, auto, monkeypatch):
    """Where the modes' refinement does not reach the double path's stop test, the modes are
    solved on the double factor (the same as ``pardiso``'s); where a refined solve stalls after
    the modes came from the single factor, the method says both."""
    k, m = shell_blocks
    double = solver.lowest_modes(k, m, 6, factor=solver.factorize(k, "pardiso", 6))
    f = solver.factorize(k, "auto", 6)
    assert isinstance(f, solver.FallbackFactor) and f.method == "pardiso-mixed" and f.forward is None
    steps = solver.MIXED_MAX_STEPS
    monkeypatch.setattr(solver, "MIXED_MAX_STEPS", 0)
    lam, phi = solver.lowest_modes(k, m, 6, factor=f)
    assert f.method == "pardiso (single precision refused: the Ritz pairs did not reach the double path's tolerance " \
                       "1e-10 in 0 refinement steps)"
    assert f.single is None and f.forward is not None
    assert np.array_equal(lam, double[0]) and np.array_equal(phi, double[1])
    monkeypatch.setattr(solver, "MIXED_MAX_STEPS", steps)
    g = solver.factorize(k, "auto", 6)
    lam, _ = solver.lowest_modes(k, m, 6, factor=g)
    assert g.method == "pardiso-mixed" and np.allclose(lam, double[0], rtol=2 * solver.BLOCK_TOL, atol=0)
    monkeypatch.setattr(solver, "MIXED_MAX_STEPS", 1)
    b = np.random.default_rng(5).standard_normal((k.shape[0], 2))
    x = g.solve(b)  # one refinement step stops short, and the double factor solves it
    assert g.method.startswith("pardiso-mixed, then pardiso (single precision refused: the refined solve stopped")
    assert np.linalg.norm(k @ x - b) / np.linalg.norm(b) < 1e-12


def test_kept_factors_take_double_precision(monkeypatch):
    """fem.assembled's interior factors (kept for many solves) take ``pardiso`` under auto; an
    explicit method stays what it is, through BRM_FACTORIZATION too."""
    monkeypatch.delenv("BRM_FACTORIZATION", raising=False)
    assert [solver.kept_method(m) for m in ("auto", "pardiso-auto", "pardiso-mixed", "superlu-nd")] == \
        ["pardiso", "pardiso", "pardiso-mixed", "superlu-nd"]
    monkeypatch.setenv("BRM_FACTORIZATION", "pardiso-mixed")
    assert solver.kept_method("auto") == "pardiso-mixed"


def test_a_failed_double_factorization_after_a_refusal_raises_its_error_at_every_use(shell_blocks, auto, monkeypatch):
    """Where the double-precision factorization fails too (here: made to), the fallback raises its
    SolverError, and so does every later use of the factor, not an AttributeError of a released one."""
    k, _ = shell_blocks
    f = solver.factorize(k, "auto", 6)

    def no_memory(*args):
        raise solver.SolverError("pardiso: out of memory (simulated)")

    monkeypatch.setattr(solver, "_pardiso_factor", no_memory)
    for use in (lambda: f.fall_back("forced"), lambda: f.single, lambda: f.forward, lambda: f.solve(np.ones(k.shape[0]))):
        with pytest.raises(solver.SolverError, match="out of memory"):
            use()
