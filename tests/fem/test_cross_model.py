"""Second-model checks: beam, shell and solid of the same tube against each other, and the
Eq 11–13 identities for every element family."""

import numpy as np
import pytest
import scipy.linalg as sla

from fem.body import receiver, transmitter
from fem.checks import self_checks
from fem.model import build_model
from fem.modes import cantilever_modes

FAMILIES = ("beam", "shell", "solid")


@pytest.fixture(scope="module")
def coarse():
    return {(b.name, f): cantilever_modes(build_model(b, f, "coarse"), n_modes=10)
            for b in (transmitter(), receiver()) for f in FAMILIES}


def first_of(res, kind):
    return res.frequencies_hz[res.mode_types.index(kind)]


@pytest.mark.parametrize("kind", ["bending_t1", "torsion", "axial"])
def test_models_agree_on_bending_torsion_axial(coarse, kind):
    """Base-clamped transmitter: the three models agree within 5 % (issue 2); the spread is
    the model-form difference (shear/ovalling of the wall) plus discretization."""
    f = np.array([first_of(coarse[("transmitter", fam)], kind) for fam in FAMILIES])
    assert np.ptp(f) / f.min() < 0.05, dict(zip(FAMILIES, f))


def test_torsion_matches_closed_form_in_every_model(coarse):
    body = transmitter()
    exact = np.sqrt(body.shear_modulus / body.density) / (4 * body.length)
    for fam in FAMILIES:
        assert first_of(coarse[("transmitter", fam)], "torsion") == pytest.approx(exact, rel=2e-3)


@pytest.mark.parametrize("family", FAMILIES)
def test_receiver_transmitter_ratio(coarse, family):
    ratio = coarse[("receiver", family)].frequencies_hz / coarse[("transmitter", family)].frequencies_hz
    assert np.allclose(ratio, np.sqrt(233.23 / 100.01), rtol=1e-6)


@pytest.mark.parametrize("family", FAMILIES)
def test_self_checks_every_family(coarse, family):
    checks = self_checks(coarse[("transmitter", family)])
    assert all(c["passed"] for c in checks.values()), checks


@pytest.mark.parametrize("family", FAMILIES)
def test_ovalling_modes_do_not_couple_and_bending_does(coarse, family):
    res = coarse[("transmitter", family)]
    frac = res.effective_mass_fraction
    for k, t in enumerate(res.mode_types):
        if t == "shell":
            assert frac[k].max() < 1e-6
    assert frac[0, 1] > 0.5  # first bending about t1 carries most of the t2 translational mass


@pytest.mark.parametrize("family, counts", [("beam", {"n_elements": 3}),
                                            ("shell", {"n_theta": 4, "n_z": 1}),
                                            ("solid", {"n_theta": 4, "n_r": 1, "n_z": 1})])
def test_sum_rule_with_all_modes(family, counts):
    """Σ_k M_AE,kᵀ M_AE,k = M_AR − (M_AA − M_AI M_II⁻¹ M_IA), to 1e-8 relative (dense solve)."""
    model = build_model(transmitter(), family, **counts)
    n_free = model.n_dof - model.dofs_per_node * np.count_nonzero(model.mesh.points[:, 2] <= 1e-9)
    res = cantilever_modes(model, n_modes=n_free, dense=True)
    p = res.part
    lhs = res.M_AE.T @ res.M_AE
    rhs = res.M_AR - (p.M_AA - p.M_IA.T @ sla.solve(p.M_II.toarray(), p.M_IA))
    assert np.linalg.norm(lhs - rhs) / np.linalg.norm(rhs) < 1e-8
