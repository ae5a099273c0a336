"""python -m brm uq: bad configurations refused before any work (exit 2, one line naming the
key, the value and the range), the files read back by independent readers, the same table from
a process pool and a Dask LocalCluster."""

import csv
from concurrent.futures import ProcessPoolExecutor

import matplotlib.image
import numpy as np
import pandas as pd
import pytest

from brm.__main__ import main
from brm.uq.config import MAX_EVALUATIONS, MAX_FE_EVALUATIONS, load_uq_config
from brm.uq.model import run_study
from brm_dyn.sweeps.sweep import dask_executor

E = {"distribution": "lognormal", "median": 1e8, "sigma_ln": 0.1}
BEAM = {"models": ["beam"], "mesh": "coarse", "n_modes": 5, "alpha_deg": [0.0, 90.0]}


@pytest.mark.parametrize("study, fragments", [
    ({"samplez": 3, "inputs": {"E": E}}, ["samplez = 3", "a top-level key"]),
    ({"inputs": {"Young": E}}, ["inputs.Young", "an input name, one of E, nu"]),
    ({"inputs": {"E": {**E, "mean": 1.0}}}, ["inputs.E.mean = 1.0", "the keys of a lognormal distribution"]),
    ({"inputs": {"inner_radius": {"distribution": "uniform", "low": 1.0, "high": 1.3}}},
     ["inputs.inner_radius", "R_i up to 1.3 m, R_o from 1.18 m", "R_i < R_o for every sample"]),
    ({"inputs": {"rho_receiver": {"distribution": "normal", "mean": 100.0, "std": 50.0}}},
     ["inputs.rho_receiver", "support [-297", "lies in [1, 25000] kg/m³"]),
    ({"samples": MAX_EVALUATIONS + 1, "inputs": {"E": E}}, [f"samples = {MAX_EVALUATIONS + 1}",
                                                          f"an integer 1..{MAX_EVALUATIONS}"]),
    ({"samples": 2048, "method": "sobol", "inputs": {"length": {"distribution": "normal", "mean": 4.0, "std": 0.1}}},
     ["samples = 2048", f"an integer 1..{MAX_FE_EVALUATIONS // 3} ({MAX_FE_EVALUATIONS} evaluations of N(D + 2) "
                        "with an FE solve each)"]),
    ({"samples": 100, "method": "sobol", "inputs": {"E": E}}, ["samples = 100", "a power of 2"]),
    ({"inputs": {"attachment_stiffness": {"distribution": "lognormal", "median": 1e9, "sigma_ln": 0.5}}},
     ["inputs.attachment_stiffness = 'base'", "attachment.kind = 'elastic'"]),
    ({"inputs": {"spacing": {"distribution": "uniform", "low": 2.0, "high": 3.0}}},
     ["inputs.spacing", "above the outer diameter"]),
])
def test_bad_configs_exit_2_naming_key_value_and_range_before_any_work(write_study, tmp_path, capsys, study,
                                                                     fragments):
    out = tmp_path / "out"
    assert main(["uq", "--config", str(write_study(study)), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("python -m brm uq: error: ") and "\n" not in err and "allowed" in err
    for f in fragments:
        assert f in err
    assert not out.exists()  # refused before any work


def test_the_command_writes_the_file_contract(write_study, tmp_path, capsys):
    pytest.importorskip("SALib", reason="the optional extra 'uq' is not installed")
    study = {**BEAM, "samples": 8, "seed": 9, "method": "sobol", "frequency_scale": 0.1, "controller": {},
             "inputs": {"E": E, "spacing": {"distribution": "uniform", "low": 2.8, "high": 3.4}}}
    out = tmp_path / "out"
    assert main(["uq", "--config", str(write_study(study)), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    with open(out / "uq_samples.csv", newline="") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    assert head[:5] == ["sample", "E", "spacing", "status", "reason"] and len(rows) == 1 + 8 * 4
    first = head.index("transmitter_beam_f1_hz")
    assert head[first:first + 5] == [f"transmitter_beam_f{k}_hz" for k in range(1, 6)]
    ff = head.index("freefree_beam_a0_r1_hz")
    assert head[ff - 1] == "receiver_beam_f5_hz" and head[ff + 10] == "freefree_beam_a90_r1_hz"
    assert head[ff + 20:ff + 23] == ["kcrit_t1_N_m", "kcrit_t2_N_m", "kcrit_t3_N_m"]
    assert head[-1] == "seed" and {r[head.index("seed")] for r in rows[1:]} == {"9"}
    assert {r[3] for r in rows[1:]} == {"ok"}
    with open(out / "uq_summary.csv", newline="") as f:
        summary = list(csv.DictReader(f))
    assert list(summary[0])[:8] == ["output", "mean", "std", "q05", "q50", "q95", "mean_ci_low", "mean_ci_high"]
    by = {r["output"]: r for r in summary}
    f1 = np.array([float(r[first]) for r in rows[1:]])
    assert float(by["transmitter_beam_f1_hz"]["mean"]) == pytest.approx(f1.mean(), rel=1e-12)
    with open(out / "uq_sobol.csv", newline="") as f:
        sobol = list(csv.DictReader(f))
    assert list(sobol[0]) == ["output", "input", "S1", "S1_conf", "ST", "ST_conf"]
    assert {r["input"] for r in sobol} == {"E", "spacing"}
    for png in ("uq_hist.png", "uq_band_beam.png", "uq_sobol.png"):
        assert matplotlib.image.imread(out / png).shape[2] in (3, 4)
    md = (out / "uq.md").read_text()
    assert "N = 8, seed = 9" in md and "Held fixed" in md and "rho_transmitter = 233.23 kg/m³" in md
    assert "32 evaluations" in capsys.readouterr().out


def test_local_pool_and_dask_local_cluster_give_identical_tables(write_study):
    pytest.importorskip("distributed", reason="the optional extra 'dask' is not installed")
    cfg = load_uq_config(write_study({**BEAM, "samples": 4, "seed": 3,
                                      "inputs": {"E": E, "outer_radius": {"distribution": "uniform", "low": 1.1,
                                                                          "high": 1.25}}}))
    with ProcessPoolExecutor(2) as pool:
        local = run_study(cfg, pool, progress=False)
    with dask_executor("local", processes=False, n_workers=1, threads_per_worker=2) as ex:
        dask = run_study(cfg, ex, progress=False)
    assert (local["status"] == "ok").all()
    pd.testing.assert_frame_equal(local, dask, check_exact=True)
