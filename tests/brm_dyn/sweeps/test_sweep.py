"""Sweeps (brm_dyn.sweeps.sweep, sweep_cases, sweep_output, cli_sweep): the same table from a local
process pool and a Dask LocalCluster, failures recorded without stopping the sweep, the
built-in lists against the printed figures, the files read back by independent readers."""

import csv
import dataclasses
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

import matplotlib.image
import numpy as np
import pandas as pd
import pytest

from brm.__main__ import main
from brm_dyn.errors import SimulationInputError
from brm_dyn.plant import fe_plant
from brm_dyn.sweeps.sweep import (FIGURES_OF_MERIT, GROWTH_LIMIT, TIMING_COLUMNS, Case, ModalSetRef, _stable_or_growing, build_plant,
                           dask_executor, run_sweep)
from brm_dyn.sweeps.cases import figure19_cases, free_free_rad_s, modal_set_refs, table_cases
from brm.report.sweep_output import write_sweep
from brm_dyn.sweeps import sweep
from modal_data import write_modal_set
from brm_kernel.thesis import FIGURE18_GAIN, FIGURE19_ROWS, FIGURE20_ROWS as FIGURE20
from modal_data.thesis_sets import thesis_modal_sets
from tests.fixtures.trusses import as_beam_set

THESIS = ModalSetRef()
_real_run_case = sweep._run_case
SHORT = {"duration_s": 2.0}


@pytest.fixture(scope="module")
def reduced_cases():
    """Four short cases: two gains, a lag filter and the NMP notches (which diverge here)."""
    cases = table_cases("18", [THESIS], **SHORT)[::6] + table_cases("20", [THESIS], **SHORT)[:1]
    return cases + [dataclasses.replace(figure19_cases(THESIS)[0], duration_s=12.0)]


def test_local_pool_and_dask_local_cluster_give_identical_tables(reduced_cases):
    pytest.importorskip("distributed", reason="the optional extra 'dask' is not installed")
    with ProcessPoolExecutor(2) as pool:
        local = run_sweep(reduced_cases, pool, progress=False)
    with dask_executor("local", processes=False, n_workers=1, threads_per_worker=2) as ex:
        dask = run_sweep(reduced_cases, ex, progress=False)
    assert list(local["status"]) == ["stable", "stable", "unstable", "unstable"]
    assert local["reason"][2].startswith("the linear closed loop is unstable")  # a slow lag-filter mode
    pd.testing.assert_frame_equal(local.drop(columns=list(TIMING_COLUMNS)), dask.drop(columns=list(TIMING_COLUMNS)),
                                  check_exact=True)
    assert (local["gain_N_m"].to_numpy() == [c.gain_N_m for c in reduced_cases]).all()  # case order kept


def test_a_timeout_a_divergence_and_a_missing_file_are_recorded_and_the_rest_returns(tmp_path):
    base = table_cases("18", [THESIS], **SHORT)[7]
    cases = [dataclasses.replace(base, timeout_s=1e-3),  # forced to fail: 1 ms of wall clock
             dataclasses.replace(base, gain_N_m=4e8, divergence_rad_s=1e-9),  # its transient "diverges"
             dataclasses.replace(base, modal_set=ModalSetRef(str(tmp_path / "t.json"), str(tmp_path / "r.json"))),
             base]
    with ProcessPoolExecutor(2) as pool:
        table = run_sweep(cases, pool, progress=False)
    assert list(table["status"]) == ["failed", "unstable", "failed", "stable"]
    assert table["reason"][0].startswith("timeout: wall-clock limit 0.001 s reached at t = ")
    assert table["reason"][1].startswith("|ω_c − ω| exceeded 1e-09 rad/s at t = ")
    assert "t.json" in table["reason"][2] and np.isnan(table["rate_error_rad_s"][2])
    assert table["reason"][3] == "" and table["rate_error_rad_s"][3] > 0
    assert list(table.columns[table.columns.get_loc("reason") + 1:][:len(FIGURES_OF_MERIT)]) == list(FIGURES_OF_MERIT)


def test_growth_classifier_on_a_known_exponential_and_a_ramp():
    t = np.linspace(0.0, 20.0, 2001)
    grow = np.exp(0.6 * t)[:, None] * np.sin(30 * t)[:, None]  # ×20 in 5 s
    status, reason, growth = _stable_or_growing(t, grow)
    assert status == "unstable" and growth == pytest.approx(np.exp(3.0), rel=0.05) and "grew" in reason
    assert _stable_or_growing(t, (1e-9 * t)[:, None])[0] == "stable"
    assert _stable_or_growing(t, np.exp(np.log(0.9 * GROWTH_LIMIT) / 5.0 * t)[:, None])[0] == "stable"


def test_builtin_lists_carry_the_printed_rows():
    f18 = table_cases("18", [THESIS])
    printed = {c.gain_N_m: c.thesis for c in f18}
    assert list(FIGURE18_GAIN) == sorted(k for k in printed if printed[k].rate_error_rad_s is not None)
    assert printed[5.04e7].status == "unstable" and printed[5.03e7].rate_error_rad_s == 5e-10
    f20 = table_cases("20", [THESIS])
    assert len(f20) == len(FIGURE20) and max(c.gain_N_m for c in f20) == 5e8
    assert all(c.compensators[0].omega_p < c.compensators[0].omega_z for c in f20)  # phase lag
    assert len(table_cases("19", modal_set_refs())) == len(FIGURE19_ROWS)


def test_figure19_notches_sit_at_the_plant_free_free_modes():
    # without coupling the free-free roots are the single-body ω (Figure 17's middle column)
    uncoupled = ModalSetRef(coupling_fraction=0.0)
    w = np.sort(np.concatenate([s.omega_rad_s for s in thesis_modal_sets().values()]))[:3]
    notches = figure19_cases(uncoupled)[0].compensators
    np.testing.assert_allclose([f.omega_z for f in notches], w, rtol=1e-12)
    assert all(f.zeta_z < 0 for f in notches)  # non-minimum phase
    # with coupling: frequencies where the Eq 24 pencil K − ω² M is singular
    from brm_dyn.freefree.eigen import assemble_free_free
    p = build_plant(THESIS)
    M, K = assemble_free_free(p.omega_tau, p.omega_rho, p.C_tau, p.C_rho, p.inertia(0.0)[0])
    for om in free_free_rad_s(p)[:3]:
        assert np.linalg.svd(K[0] - om**2 * M[0], compute_uv=False)[-1] < 1e-8 * np.abs(K).max()


def _write_layout(layout, path):
    lines = [f"com_tolerance_m = {layout.com_tolerance_m!r}", "[gimbal]", 'axis = "t1"']
    for b in ("transmitter", "receiver"):
        p = layout.placement(b)
        lines += [f"[{b}]", f"origin_m = {list(map(float, p.origin_m))}",
                  f"attachment_m = {list(map(float, p.attachment_m))}"]
    path.write_text("\n".join(lines) + "\n")


def test_fe_pair_from_files_and_the_cli_writes_readable_tables(tmp_path, truss_sets, truss_layout):
    for s in truss_sets.values():
        write_modal_set(tmp_path, as_beam_set(s))
    _write_layout(truss_layout, tmp_path / "layout.toml")
    ref = ModalSetRef(str(tmp_path / "transmitter.beam.json"), str(tmp_path / "receiver.beam.json"),
                      n_modes=3, layout=str(tmp_path / "layout.toml"))
    direct = fe_plant(truss_sets, truss_layout, 3)
    np.testing.assert_array_equal(build_plant(ref).C_rho, direct.C_rho)
    assert ref.label == "FE beam" and dataclasses.replace(ref, frequency_scale=0.1).label == "FE beam ω×0.1"

    out = tmp_path / "out"
    argv = ["sweep", "--table", "20", "--modal-set", f"{tmp_path}:beam", "--n-modes", "3", "--layout",
            str(tmp_path / "layout.toml"), "--frequency-scales", "0.1", "--duration", "1", "--workers", "2",
            "--quiet", "--out", str(out)]
    assert main(argv) == 0
    with open(out / "sweep_fig20.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * len(FIGURE20)
    assert {r["modal_set"] for r in rows} == {THESIS.label, "FE beam ω×0.1"}
    assert {r["status"] for r in rows} <= {"stable", "unstable"}
    assert all((r["status"] == "unstable") == (float(r["linear_stability"]) > 1e-9) for r in rows)  # 1 s: no growth seen
    assert [float(r["thesis_rate_error_rad_s"]) for r in rows[:len(FIGURE20)]] == [row[5] for row in FIGURE20]
    assert all(float(r["rate_error_rad_s"]) > 0 for r in rows)
    image = matplotlib.image.imread(out / "sweep_fig20.png")
    assert image.ndim == 3 and image.shape[1] > image.shape[0] > 300


@pytest.mark.parametrize("extra, needle", [
    (["--modal-set", "nowhere:beam"], "--modal-set"), (["--modal-set", "a.json"], "--modal-set"),
    (["--frequency-scales", "1,-2"], "--frequency-scales"), (["--timeout", "0"], "--timeout"),
    (["--no-thesis"], "--no-thesis"), (["--loop-delay", "0.01"], "--loop-delay"),
    (["--sample-period", "nan"], "--sample-period")])
def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, capsys, extra, needle):
    assert main(["sweep", "--table", "18", "--out", str(tmp_path), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err


def test_write_sweep_draws_thresholds_and_replaces_whole(tmp_path, reduced_cases):
    rows = [{"status": "stable", "reason": "", **dict.fromkeys(FIGURES_OF_MERIT, 1e-9 * (i + 1)),
             "growth": 1.0, "linear_stability": -1.0, "linear_critical_gain_N_m": (5e7, np.inf)[i % 2],
             "t_end_s": 2.0, "n_rhs": 10, "wall_s": 0.1} for i in range(len(reduced_cases))]
    from brm_dyn.sweeps.sweep import sweep_table
    df = sweep_table(reduced_cases, rows)
    csv_path, png_path = write_sweep(df, "18", tmp_path)
    assert pd.read_csv(csv_path).shape == df.shape and png_path.stat().st_size > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sweep_fig18.csv", "sweep_fig18.png"]


def _exit_at_gain(case):
    """A worker killer for the test below (os._exit: no exception, the process is gone)."""
    if case.gain_N_m == 2e4:
        os._exit(3)
    return _real_run_case(case)


def test_a_case_that_kills_its_worker_is_the_only_one_failed(monkeypatch):
    cases = table_cases("18", [THESIS], duration_s=0.5)[:4]
    monkeypatch.setattr(sweep, "_run_case", _exit_at_gain)  # inherited by the forked workers
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork")) as pool:
        table = run_sweep(cases, pool, progress=False)
    assert list(table["status"]) == ["stable", "failed", "stable", "stable"]
    assert table["reason"][1].startswith("worker process died (BrokenProcessPool")


def test_linear_critical_gain_of_a_sampled_loop_is_bracketed_by_the_nonlinear_runs():
    base = table_cases("18", [THESIS], duration_s=3.0, sample_period_s=0.02)[0]
    with ProcessPoolExecutor(2) as pool:
        k_crit = run_sweep([base], pool, progress=False)["linear_critical_gain_N_m"][0]
        table = run_sweep([dataclasses.replace(base, gain_N_m=f * k_crit) for f in (0.8, 1.25)], pool, progress=False)
    # the rigid estimate 2 I_eff / (τ T_s) of the per-sample rate loop (CSI-NOTES), lowest axis
    i_eff = np.linalg.eigvalsh(build_plant(THESIS).effective_inertia(0.0))[0]
    assert 0.5 < k_crit / (2 * i_eff / (0.01 * 0.02)) < 1.5
    assert list(table["status"]) == ["stable", "unstable"]
    assert table["linear_stability"][0] < 0 < table["linear_stability"][1]
    assert table["reason"][1].startswith("|ω_c − ω| exceeded")  # the nonlinear run diverges by itself


def test_modal_damping_reaches_the_run_the_linear_columns_and_the_table():
    from brm_dyn.control.linear import closed_loop
    from brm_dyn.sweeps.sweep import case_columns
    base = table_cases("18", [THESIS], duration_s=0.5)[-1]
    damped = dataclasses.replace(base, damping_ratio=0.02)
    r0, r1 = sweep._run_case(base), sweep._run_case(damped)
    plant = build_plant(THESIS)
    assert r1["linear_stability"] == closed_loop(plant, damped.controller(), zeta=0.02).stability_measure()
    assert r1["linear_stability"] < r0["linear_stability"] and r1["rate_error_rad_s"] != r0["rate_error_rad_s"]
    assert case_columns(damped)["modal_damping_ratio"] == 0.02 and "modal_damping_ratio" not in case_columns(base)
    with pytest.raises(SimulationInputError, match="damping_ratio"):
        dataclasses.replace(base, damping_ratio=-0.1)


POOL_HOLDER = """
import os, sys, time
from brm_dyn.sweeps.sweep import default_executor
from brm_kernel.atomic import exclusive_lock
with exclusive_lock(sys.argv[1]):
    pool = default_executor(2)
    print(*sorted({f.result() for f in [pool.submit(os.getpid) for _ in range(4)]}), flush=True)
    time.sleep(60)
"""


def test_sweep_workers_die_with_their_parent_and_leave_the_lock_free(tmp_path):
    """Issue 22 item 6: a sweep whose main process was killed left its workers running and
    holding the lock, and the next sweep was refused naming a dead pid."""
    import signal
    import subprocess
    import sys
    import time
    from brm_kernel.atomic import exclusive_lock
    from tests.fault_injection import REPO
    p = subprocess.Popen([sys.executable, "-c", POOL_HOLDER, str(tmp_path)], stdout=subprocess.PIPE, text=True,
                         env={**os.environ, "PYTHONPATH": str(REPO)})
    workers = [int(w) for w in p.stdout.readline().split()]
    assert workers and p.pid not in workers
    p.send_signal(signal.SIGKILL)
    p.wait()
    deadline = time.monotonic() + 10
    alive = set(workers)
    while alive and time.monotonic() < deadline:
        for w in list(alive):
            try:
                os.kill(w, 0)
            except ProcessLookupError:
                alive.discard(w)
        time.sleep(0.05)
    assert not alive, f"workers {alive} outlived their parent"
    messages = []
    with exclusive_lock(tmp_path, notify=messages.append):
        assert messages == []  # free, not taken over
