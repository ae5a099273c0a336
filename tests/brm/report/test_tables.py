"""Report tables (brm/report/tables.py) on small hand-made inputs."""

from types import SimpleNamespace

import numpy as np
import pytest

from brm.report import tables


def _set(passed: bool):
    return SimpleNamespace(checks={"orthonormality_max_abs": {"value": 1e-15 if passed else 1.0, "limit": 1e-10,
                                                               "passed": passed}})


def _freefree(rigid_ok, residual):
    return SimpleNamespace(rigid_ok=np.array(rigid_ok), max_residual=np.array(residual))


def test_checks_rows_and_status():
    sets = {("transmitter", "beam"): _set(True), ("receiver", "beam"): _set(False)}
    ff = {"beam": _freefree([True, False, False], [1e-18, 1e-9, 2e-8])}
    df = tables.checks(sets, ff)
    assert list(df.columns) == ["scope", "check", "value", "limit", "status"]
    status = dict(zip(df["scope"] + ":" + df["check"], df["status"]))
    assert status == {"transmitter.beam:orthonormality_max_abs": "PASS",
                      "receiver.beam:orthonormality_max_abs": "FAIL",
                      "freefree.beam:rigid_modes_found_at_every_alpha": "FAIL",
                      "freefree.beam:eigen_residual_max_rel": "FAIL"}
    assert df.loc[df["check"] == "rigid_modes_found_at_every_alpha", "value"].item() == 2
    assert df.loc[df["check"] == "eigen_residual_max_rel", "value"].item() == pytest.approx(2e-8)


def test_timing_summary_total():
    text = tables.timing_summary({"meshing": 1.25, "eigen solves": 2.5})
    assert text.splitlines()[-1].split() == ["sum", "of", "the", "stages", "3.75"]
    assert len(text.splitlines()) == 4
    # an indented key is a part of the stage above it: shown, not added to the total again
    text = tables.timing_summary({"truth": 3.0, "  full FE free-free, solid, α = 0°": 2.0})
    assert text.splitlines()[-1].split() == ["sum", "of", "the", "stages", "3.00"] and "  full FE" in text


def test_empty_tables_keep_their_header_row(tmp_path):
    """A beam-only coarse run wrote 1-byte model_form_vs_solid.csv and convergence.csv that
    pandas cannot read (EmptyDataError)."""
    import pandas as pd

    from brm.report import tables
    from brm.report.markdown import write_table_csv
    for name, df in (("model_form", tables.model_form({})),
                     ("convergence", tables.convergence({}, "coarse", None))):
        write_table_csv(df, tmp_path / f"{name}.csv")
        back = pd.read_csv(tmp_path / f"{name}.csv")
        assert back.empty and list(back.columns) == list(df.columns) and len(df.columns) >= 4
