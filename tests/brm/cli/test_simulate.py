"""``python -m brm_dyn simulate``: the files it writes, read back by other readers, and its exit codes."""

import json

import numpy as np
import pandas as pd
import pytest
import scipy.io

from brm.__main__ import main


def test_simulate_writes_histories_plot_summary_and_mat(tmp_path):
    out = tmp_path / "run"
    assert main(["simulate", "--gain", "5.12e6", "--duration", "2", "--n-output", "201", "--sample-period", "0.02",
                 "--filter", "lag:14,6,1,1.5", "--out", str(out)]) == 0
    df = pd.read_csv(out / "simulation.csv")
    assert len(df) == 201 and df["t_s"].iloc[-1] == pytest.approx(2.0)
    q = df[["q_E1", "q_E2", "q_E3", "q_E4"]].to_numpy()
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(df["angle_error_rad"], 2 * np.arctan2(np.linalg.norm(q[:, :3], axis=1), np.abs(q[:, 3])))
    summary = json.loads((out / "figures_of_merit.json").read_text())
    assert summary["figures_of_merit"]["angle_error_rad"] == pytest.approx(df["angle_error_rad"].iloc[-1])
    assert summary["sample_period_s"] == 0.02 and len(summary["linear_critical_gain_N_m"]) == 3
    mat = scipy.io.loadmat(out / "closed_loop.mat")
    assert mat["Ts"].item() == 0.02 and mat["A"].shape[0] == mat["states"].size
    assert (out / "simulation.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("argv, name", [(["--gain", "-1"], "--gain"), (["--gain", "1e5", "--filter", "nmp:1,2"], "--filter"),
                                        (["--gain", "1e5", "--loop-delay", "0.01"], "loop_delay_s"),
                                        (["--gain", "1e5", "--modal-set", "nowhere:beam"], "--modal-set")])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, name):
    assert main(["simulate", *argv, "--duration", "0.1", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and name in err[0]


def test_damping_ratio_reaches_the_simulation_and_the_linear_model(tmp_path):
    from brm_dyn.control.laws import Controller
    from brm_dyn.control.linear import closed_loop
    from brm_dyn.plant import thesis_preset_plant
    out = tmp_path / "run"
    assert main(["simulate", "--gain", "5.03e7", "--duration", "1", "--n-output", "11", "--damping-ratio", "0.02",
                 "--out", str(out)]) == 0
    summary = json.loads((out / "figures_of_merit.json").read_text())
    plant = thesis_preset_plant()
    assert summary["modal_damping_ratio"] == [0.02] * (plant.n_tau + plant.n_rho)
    mat = scipy.io.loadmat(out / "closed_loop.mat")
    np.testing.assert_array_equal(mat["A"], closed_loop(plant, Controller.thesis(5.03e7), zeta=0.02).A)
    undamped = closed_loop(plant, Controller.thesis(5.03e7)).A
    assert not np.array_equal(mat["A"], undamped) and summary["linear_stability_measure"] < 0


@pytest.mark.parametrize("value", ["-0.1", "0.1,0.2", "x"])
def test_bad_damping_ratio_is_one_line_and_exit_2(tmp_path, capsys, value):
    assert main(["simulate", "--gain", "1e5", "--damping-ratio", value, "--duration", "0.1",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and ("zeta" in err[0] or "--damping-ratio" in err[0]), err


def test_swapped_modal_sets_are_named(tmp_path, capsys):
    from modal_data.io import write_modal_set
    from tests.fixtures.modal_sets import build_fe_set
    t = write_modal_set(tmp_path, build_fe_set(body="transmitter"))
    r = write_modal_set(tmp_path, build_fe_set(seed=1, body="receiver"))
    assert main(["simulate", "--gain", "1e5", "--modal-set", f"{r},{t}", "--duration", "0.1",
                 "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "given as the transmitter, holds the receiver's set" in err[0], err


def test_outputs_replaced_whole_and_leftovers_cleaned(tmp_path):
    """Issue 22 item 4: a kill between the renames left new CSV beside old PNG/JSON/.mat, and
    its .tmp files stayed."""
    from brm.cli.simulate import OUTPUTS
    from tests.fault_injection import check_one_transaction
    base = ["simulate", "--duration", "0.2", "--n-output", "21"]
    check_one_transaction(main, "brm.__main__", tmp_path / "o", [*base, "--gain", "5.12e6"],
                          [*base, "--gain", "4e6"], [f for f in OUTPUTS if f != "simulation.png"])


def test_rtol_help_names_the_integrator_that_runs(capsys):
    """--rtol's help named DOP853; the integrator is the compiled dopri5 (Dormand–Prince 5(4))."""
    with pytest.raises(SystemExit):
        main(["simulate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "DOP853" not in text and "compiled Dormand–Prince 5(4) (dopri5) integrator" in text


def test_a_run_loads_only_what_it_uses(tmp_path):
    """The default run (compiled dopri5, one plot) imports none of the sweep's pandas and tqdm,
    scipy's optimizers and integrators, and compiles or loads no RK4 (docs/MEASUREMENTS.md, CLI latency)."""
    import subprocess
    import sys
    from pathlib import Path

    code = ("import sys; from brm.__main__ import main; "
            f"assert main(['simulate', '--gain', '5.03e7', '--duration', '0.1', '--out', {str(tmp_path)!r}]) == 0; "
            "from brm_dyn.simulation import compiled; "
            "print(sorted(m for m in ('pandas', 'tqdm', 'scipy.optimize', 'scipy.integrate') if m in sys.modules)); "
            "print(len(compiled.rk4.overloads), len(compiled.dopri5.overloads))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600,
                       cwd=Path(__file__).resolve().parents[3])
    assert r.returncode == 0, r.stderr
    assert r.stdout.split("\n")[-3:-1] == ["[]", "0 1"]
