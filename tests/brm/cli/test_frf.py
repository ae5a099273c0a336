"""``python -m brm frf`` (and the ``python -m brm_dyn frf`` shim): the CSVs hold brm_dyn.control.frf's
responses bit for bit (repr-exact floats) with ζ and α stated, the interface CSVs appear for an FE
pair, the Bode plot is written, bad input exits 2 with one line."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from brm.__main__ import main
from brm_dyn.control.frf import apparent_mass, plant_response
from brm_dyn.plant import thesis_preset_plant
from modal_data.io import read_modal_set
from tests.brm.cli.test_freefree import files, layout_file  # noqa: F401 (module fixtures: an FE pair on disk)

REPO = Path(__file__).resolve().parents[3]


def test_preset_plant_frf_csv_is_the_library_response(tmp_path):
    assert main(["frf", "--points", "120", "--damping-ratio", "0.01", "--alpha", "30", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "frf_plant.csv").read_text()
    assert text.startswith("# ") and "zeta = 0.01" in text.splitlines()[0] and "alpha = 30 deg" in text.splitlines()[0]
    table = pd.read_csv(tmp_path / "frf_plant.csv", comment="#")
    w = table["omega_rad_s"].to_numpy()
    np.testing.assert_array_equal(w, np.geomspace(0.1, 1000.0, 120))
    r = plant_response(thesis_preset_plant(), w, np.radians(30.0), 0.01)
    np.testing.assert_array_equal(table["theta_t2_per_u_t2_mag"], np.abs(r.theta[:, 1, 1]))
    np.testing.assert_array_equal(table["eta_tau1_per_u_t1_phase_deg"], np.degrees(np.angle(r.eta[:, 0, 0])))
    assert (tmp_path / "frf.png").stat().st_size > 0 and not list(tmp_path.glob("frf_interface_*.csv"))


def test_fe_pair_adds_the_interface_force_csvs(files, layout_file, tmp_path):  # noqa: F811
    pair = f"{files['json']['transmitter']},{files['json']['receiver']}"
    assert main(["frf", "--modal-set", pair, "--layout", str(layout_file), "--points", "50", "--out",
                 str(tmp_path)]) == 0
    for body in ("transmitter", "receiver"):
        table = pd.read_csv(tmp_path / f"frf_interface_{body}.csv", comment="#")
        m = apparent_mass(read_modal_set(files["json"][body]), table["omega_rad_s"].to_numpy(), 0.005)
        np.testing.assert_array_equal(table["M_tx_tx_mag"], np.abs(m[:, 0, 0]))
        np.testing.assert_array_equal(table["M_rx_ty_phase_deg"], np.degrees(np.angle(m[:, 3, 1])))


@pytest.mark.parametrize("argv, name", [(["--omega-min", "0"], "--omega-min"), (["--points", "1"], "--points"),
                                        (["--damping-ratio", "-0.1"], "--damping-ratio")])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, argv, name):
    assert main(["frf", *argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and name in err[0] and "Traceback" not in err[0]


def test_the_brm_dyn_shim_offers_frf():
    r = subprocess.run([sys.executable, "-m", "brm_dyn", "frf", "--help"], cwd=REPO, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0 and "--damping-ratio" in r.stdout and "apparent mass" in r.stdout
