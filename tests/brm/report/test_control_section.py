"""The report's control–structure interaction section: its CSVs read back equal the study's
numbers, and its prose states the counts and thresholds it computed."""

import numpy as np
import pandas as pd
import pytest

from brm.report.control_section import control_structure_interaction
from brm.report.inputs import ReportInputs


@pytest.fixture(scope="module")
def study(thesis_control_study):
    return thesis_control_study


def test_section_tables_and_prose_come_from_the_study(study, tmp_path):
    inp = ReportInputs(*([None] * 12), control=study)
    text = control_structure_interaction(inp, tmp_path)
    f18 = pd.read_csv(tmp_path / "csi_figure18.csv")
    np.testing.assert_allclose(f18["rate_rad_s"], [r.rate_rad_s for r in study.figure18], rtol=1e-9)
    thr = pd.read_csv(tmp_path / "csi_thresholds.csv")
    np.testing.assert_allclose(thr.loc[0, ["K_crit_t1_N_m", "K_crit_t2_N_m", "K_crit_t3_N_m"]].to_numpy(float),
                               study.hypotheses["zoh"].critical_gains, rtol=1e-9)
    n_ok = sum(r.rate_within_rounding for r in study.figure18 if r.gain >= 1.28e6)
    assert text.startswith("## Control–structure interaction") and f"{n_ok} of 4 well-damped rows" in text
    assert f"T_s = {1e3 * study.hypotheses['zoh'].period_s:.2f} ms" in text
    assert study.nonlinear_growth[0.97] < 1.0 and np.isinf(study.nonlinear_growth[1.03])
    # issue 22: the discretization choice and the sampled NMP-notch threshold it moves
    np.testing.assert_allclose([study.nmp_notch_thresholds[m] for m in ("zoh", "tustin")], [3.68e7, 5.04e7], rtol=2e-3)
    assert f"K = {study.nmp_notch_thresholds['zoh']:.3g} N·m with the compensators' ZOH equivalents" in text


def test_no_study_no_section(tmp_path):
    assert control_structure_interaction(ReportInputs(*([None] * 12)), tmp_path) == ""


def test_damped_margins_line_states_zeta_and_agrees_with_python_control(study):
    pytest.importorskip("control")
    from brm.report.control_section import damped_margins_lines
    from brm.studies.thesis_control import MARGIN_ZETA
    (line,) = damped_margins_lines(study.damped_margins)
    assert f"ζ = {MARGIN_ZETA:g}" in line and "t1: 121.946 rad/s, 67.72° (python-control: 121.946 rad/s, 67.72°)" in line
