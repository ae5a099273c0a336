"""brm.uq.model: the exact shortcuts (E only: every frequency lognormal with half the spread;
the densities: each body's frequencies blind to the other's density), a geometry sample's FE
frequencies against a direct FE run, failed samples recorded with their reason."""

import math
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor

import numpy as np
import pytest
from scipy import stats

from brm.uq import model as uq_model
from brm.uq.config import load_uq_config
from brm.uq.model import evaluate, run_study, sample_values, scaled_set, solve_sets
from brm.uq.statistics import sobol_indices
from brm_dyn.control.laws import Controller, Feedforward
from brm_dyn.control.linear import critical_gains, sampled_critical_gains
from brm_dyn.spacecraft.layout import BODIES
from fem.body import HollowCylinder, preset
from fem.model import build_model
from fem.modes import cantilever_modes

BEAM = {"models": ["beam"], "mesh": "coarse", "n_modes": 5, "alpha_deg": [0.0, 90.0]}
E0 = preset("transmitter").youngs_modulus


def _frequency_columns(table):
    return [c for c in table.columns if c.endswith("_hz")]


@pytest.mark.slow  # N = 2000 evaluations: 15–45 s on the 2 shared cores; the second tier
def test_only_E_lognormal_gives_lognormal_frequencies_with_half_the_spread(write_study):
    """ω² ∝ E on the same mesh: ln f = ln f₀ + (ln E − ln E₀)/2 for every cantilever and free-free
    root, so each is lognormal with σ_lnE/2 and median f₀ √(e^μ / E₀) (KS test, N = 2000)."""
    median, sigma = 1.2e8, 0.1
    cfg = load_uq_config(write_study({**BEAM, "samples": 2000, "seed": 5,
                                      "inputs": {"E": {"distribution": "lognormal", "median": median,
                                                       "sigma_ln": sigma}}}))
    with ProcessPoolExecutor(2) as pool:
        table = run_study(cfg, pool, progress=False)
    assert (table["status"] == "ok").all()
    nominal = evaluate(cfg, solve_sets(cfg, sample_values(cfg)), sample_values(cfg))
    checked = 0
    for col in _frequency_columns(table):
        f = table[col].to_numpy(float)
        if np.isnan(nominal[col]):  # a free-free root outside the converged band: so in every sample
            assert np.isnan(f).all(), col
            continue
        law = stats.norm(math.log(nominal[col] * math.sqrt(median / E0)), sigma / 2)
        assert stats.kstest(np.log(f), law.cdf).pvalue > 0.01, col
        checked += 1
    assert checked >= 2 * 5 + len(cfg.alpha_deg)  # every cantilever mode and the converged roots at each angle
    assert np.ptp(table["beam_bound_ratio"]) <= 1e-12 * table["beam_bound_ratio"].max()
    s = solve_sets(cfg, sample_values(cfg))["beam"]["transmitter"]
    scaled = scaled_set(s, 1.37 * E0, s.material["density"])
    assert np.array_equal(scaled.M_AE, s.M_AE) and np.array_equal(scaled.M_AR, s.M_AR)  # M_AE does not move
    np.testing.assert_allclose(scaled.frequencies_hz / s.frequencies_hz, math.sqrt(1.37), rtol=1e-14)


def test_densities_only_each_body_blind_to_the_other_density(write_study):
    pytest.importorskip("SALib", reason="the optional extra 'uq' is not installed")
    cfg = load_uq_config(write_study({**BEAM, "alpha_deg": [0.0], "method": "sobol", "samples": 128, "seed": 2,
                                      "inputs": {"rho_transmitter": {"distribution": "normal", "mean": 233.23,
                                                                     "std": 20.0},
                                                 "rho_receiver": {"distribution": "uniform", "low": 80.0,
                                                                  "high": 120.0}}}))
    with ThreadPoolExecutor(2) as ex:
        table = run_study(cfg, ex, progress=False)
    outputs = [c for c in table.columns if c.endswith("_hz") and not c.startswith("freefree")]
    sob, _ = sobol_indices(table, outputs, cfg.names, cfg.seed)
    st = sob.set_index(["output", "input"])["ST"]
    for k in range(1, 6):
        assert st[(f"transmitter_beam_f{k}_hz", "rho_receiver")] < 0.01
        assert st[(f"receiver_beam_f{k}_hz", "rho_transmitter")] < 0.01
        assert st[(f"transmitter_beam_f{k}_hz", "rho_transmitter")] > 0.9
        assert st[(f"receiver_beam_f{k}_hz", "rho_receiver")] > 0.9
    # the free-free roots feel both
    ff = sobol_indices(table, ["freefree_beam_a0_r1_hz"], cfg.names, cfg.seed)[0]
    assert (ff["ST"] > 0.01).all()


def test_a_geometry_sample_equals_a_direct_fe_run(write_study):
    cfg = load_uq_config(write_study({"models": ["solid"], "mesh": "coarse", "n_modes": 5, "alpha_deg": [0.0],
                                      "samples": 2, "seed": 4,
                                      "inputs": {"inner_radius": {"distribution": "uniform", "low": 0.70,
                                                                  "high": 0.85},
                                                 "length": {"distribution": "normal", "mean": 4.0, "std": 0.1}}}))
    with ThreadPoolExecutor(1) as ex:
        table = run_study(cfg, ex, progress=False)
    assert (table["status"] == "ok").all()
    for _, row in table.iterrows():
        for b in BODIES:
            body = HollowCylinder(**{**preset(b).as_dict(), "inner_diameter": 2 * row["inner_radius"],
                                     "length": row["length"]})
            direct = cantilever_modes(build_model(body, "solid", "coarse"), None, 10).frequencies_hz[:5]
            ours = row[[f"{b}_solid_f{k}_hz" for k in range(1, 6)]].to_numpy(float)
            np.testing.assert_allclose(ours, direct, rtol=1e-10, atol=0)


def _fail_long_tubes(cfg, values):
    if values["length"] > 4.0:
        raise ValueError(f"forced failure at L = {values['length']:.4g} m")
    return _real_solve(cfg, values)


_real_solve = uq_model.solve_sets


def test_a_failed_sample_is_recorded_with_its_reason_and_the_others_return(write_study, monkeypatch):
    monkeypatch.setattr(uq_model, "solve_sets", _fail_long_tubes)
    cfg = load_uq_config(write_study({**BEAM, "samples": 6, "seed": 1,
                                      "inputs": {"length": {"distribution": "uniform", "low": 3.9, "high": 4.1}}}))
    with ThreadPoolExecutor(2) as ex:
        table = run_study(cfg, ex, progress=False)
    long = table["length"] > 4.0
    assert long.any() and (~long).any()
    assert (table.loc[long, "status"] == "failed").all() and (table.loc[~long, "status"] == "ok").all()
    assert table.loc[long, "reason"].str.startswith("ValueError: forced failure at L = ").all()
    assert table.loc[long, "transmitter_beam_f1_hz"].isna().all()
    assert list(table["sample"]) == list(range(6))


def test_direct_critical_gains_equal_the_bisection(write_study):
    """The unit-circle crossings of the gain-linear loop (sampled_critical_gains, one generalized
    eigenproblem per axis) give critical_gains' bisection to 1e-7 relative (its rtol 1e-9) on
    random samples of E, both densities, the spacing, the gain and τ, on two models."""
    cfg = load_uq_config(write_study({**BEAM, "models": ["beam", "shell"], "frequency_scale": 0.1, "samples": 4,
                                      "seed": 3, "controller": {"control_modes": 4},
                                      "inputs": {"E": {"distribution": "lognormal", "median": 1e8, "sigma_ln": 0.5},
                                                 "rho_transmitter": {"distribution": "uniform", "low": 150.0,
                                                                     "high": 300.0},
                                                 "spacing": {"distribution": "uniform", "low": 2.8, "high": 4.0},
                                                 "tau": {"distribution": "uniform", "low": 0.005, "high": 0.05}}}))
    task = uq_model.tasks(cfg, uq_model.design(cfg.inputs, 4, cfg.method, cfg.seed))[0]
    compared = 0
    for _, values in task.samples:
        controller = Controller(values["gain"], values["tau"], (), Feedforward.NONE, cfg.controller["sample_period"])
        for m in cfg.models:
            plant = uq_model.sample_plant(cfg, task.sets, values, m)
            direct = sampled_critical_gains(plant, controller)
            bisected = critical_gains(plant, controller, n_scan=17, rtol=1e-9)
            np.testing.assert_allclose(direct, bisected, rtol=1e-7)
            compared += int(np.isfinite(bisected).sum())
    assert compared == 4 * 2 * 3  # every axis of every sample has a finite crossing to compare


def test_critical_gains_on_every_model_and_the_bandwidth(write_study):
    """Each model gets its own critical gains (columns kcrit_<model>_t<i>_N_m with two models);
    the control bandwidth is the PD's rigid-body crossover |k (1/2 + jωτ) / (I ω²)| = 1."""
    cfg = load_uq_config(write_study({**BEAM, "models": ["beam", "shell"], "frequency_scale": 0.1, "samples": 2,
                                      "seed": 1, "controller": {"control_modes": 4},
                                      "inputs": {"gain": {"distribution": "lognormal", "median": 5e6,
                                                          "sigma_ln": 0.3}}}))
    task = uq_model.tasks(cfg, uq_model.design(cfg.inputs, 2, cfg.method, cfg.seed))[0]
    _, values = task.samples[0]
    out = evaluate(cfg, task.sets, values)
    assert set(uq_model.output_columns(cfg)["contract"]) >= {f"kcrit_{m}_t{i}_N_m" for m in cfg.models for i in (1, 2, 3)}
    controller = Controller(values["gain"], values["tau"], (), Feedforward.NONE, cfg.controller["sample_period"])
    decided = 0
    for m in cfg.models:
        plant = uq_model.sample_plant(cfg, task.sets, values, m)
        k = [out[f"kcrit_{m}_t{i}_N_m"] for i in (1, 2, 3)]
        np.testing.assert_allclose(k, sampled_critical_gains(plant, controller), rtol=1e-12)
        for a in cfg.alpha_deg:
            inertia = np.diag(plant.inertia(math.radians(a))[0])
            w = 2 * math.pi * out[f"bandwidth_{m}_a{a:g}_hz"]
            loop = np.abs(values["gain"] * (0.5 + 1j * w * values["tau"]) / (inertia * w ** 2))
            assert loop.max() == pytest.approx(1.0, rel=1e-12)  # the widest axis crosses over there
            f1, below = out[f"freefree_{m}_a{a:g}_r1_hz"], out[f"below_bandwidth_{m}_a{a:g}"]
            assert np.isnan(below) if np.isnan(f1) else below == float(f1 < w / (2 * math.pi))
            decided += np.isfinite(below)
    assert decided >= 2 and out["kcrit_beam_t1_N_m"] != out["kcrit_shell_t1_N_m"]


def test_scaled_inputs_share_one_nominal_solve(write_study, monkeypatch):
    """E, ρ, the spacing and the gain need no FE solve: one cantilever solve per study (the
    nominal, scaled per sample by fem.scaling), however many samples."""
    calls = []
    real = uq_model.cantilever_modes_shared
    monkeypatch.setattr(uq_model, "cantilever_modes_shared", lambda *a, **k: calls.append(1) or real(*a, **k))
    cfg = load_uq_config(write_study({**BEAM, "samples": 60, "seed": 2, "controller": {"control_modes": 4},
                                      "inputs": {"E": {"distribution": "lognormal", "median": 1e8, "sigma_ln": 0.1},
                                                 "rho_receiver": {"distribution": "normal", "mean": 100.0, "std": 5.0},
                                                 "spacing": {"distribution": "uniform", "low": 2.8, "high": 3.4},
                                                 "gain": {"distribution": "lognormal", "median": 5e6,
                                                          "sigma_ln": 0.5}}}))
    with ThreadPoolExecutor(2) as ex:
        table = run_study(cfg, ex, progress=False)
    assert (table["status"] == "ok").all() and len(calls) == 1
