"""The free-free CSV and PNG (brm/report/freefree_output.py), read back independently."""

import csv

import numpy as np
import pytest

from brm_dyn.freefree.thesis_case import thesis_free_free
from brm.report.freefree_output import plot_frequencies, write_frequency_csv

ALPHA = np.linspace(0.0, np.pi, 5)


def test_csv_and_plot(tmp_path):
    res = thesis_free_free(ALPHA, with_coupling=False)  # ten real roots at every angle
    path = write_frequency_csv(res, tmp_path / "ff.csv")
    rows = list(csv.DictReader(open(path)))
    assert len(rows) == 5 and "f10_hz" in rows[0] and "f11_hz" not in rows[0]
    assert float(rows[-1]["alpha_deg"]) == pytest.approx(180.0)
    assert float(rows[2]["f1_hz"]) == pytest.approx(res.frequencies_hz[2, 0].real, rel=1e-8)
    assert rows[0]["m_positive_definite"] == "True" and rows[0]["n_unstable"] == "0"
    png = plot_frequencies(res, tmp_path / "ff.png", reference_hz={"cantilever": [1.0, 2.0]})
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_imaginary_roots_written_with_j(tmp_path):
    res = thesis_free_free([0.0])
    rows = list(csv.DictReader(open(write_frequency_csv(res, tmp_path / "t.csv"))))
    assert rows[0]["f1_hz"].endswith("j") and rows[0]["n_unstable"] == "3"
