"""The project's error vocabulary (brm_kernel/errors.py): every package's bad input is an
InputError worded one way; failures of accepted computations are ComputationErrors, never input
errors."""

import os

import pytest
import scipy.integrate

import fem.calculix_check
from brm_dyn.errors import BrmDynError, IntegrationError
from brm_dyn.spacecraft.layout import load_layout
from brm_dyn.plant import thesis_plant
from brm_dyn.simulation.engagement import simulate
from brm.report.config import ConfigError, parse_models
from fem.body import preset
from fem.errors import CalculiXError, FEInputError
from fem.model import build_mesh
from brm.cli.common import BadInput, bad_option
from brm_dyn.errors import ControlInputError, check
import brm.report.config
import fem.errors
import brm_kernel.errors
from brm_kernel.errors import ComputationError, InputError, ModalDataError, not_allowed
from modal_data.thesis_sets import thesis_modal_set


@pytest.mark.parametrize("call, error, head", [
    (lambda: build_mesh(preset("transmitter"), "solid", "coarse", n_theta=-4), FEInputError, "n_theta = -4"),
    (lambda: thesis_modal_set("mirror"), ModalDataError, "body = 'mirror'"),
    (lambda: thesis_modal_set("transmitter").with_frequency_scale(-1.0), ModalDataError, "frequency scale = -1.0"),
    (lambda: load_layout("/nonexistent/layout.toml"), BrmDynError, "layout"),
    (lambda: parse_models("beam,foo"), ConfigError, "--models = 'beam,foo'"),
])
def test_every_input_error_is_one_family_and_one_form(call, error, head):
    with pytest.raises(error) as e:
        call()
    assert isinstance(e.value, InputError) and isinstance(e.value, ValueError)
    assert not isinstance(e.value, ComputationError)
    msg = str(e.value)
    assert msg.startswith(head) and "\n" not in msg
    if " = " in head:
        assert " is not allowed; allowed: " in msg


def _raise(error):
    raise error


@pytest.mark.parametrize("raise_it, error", [
    (lambda *a: fem.errors.require(False, *a), FEInputError),
    (lambda *a: brm.report.config._require(False, *a), ConfigError),
    (lambda *a: check(False, ControlInputError, *a), ControlInputError),
    (lambda *a: brm_kernel.errors.require(False, *a), ModalDataError),
    (lambda *a: _raise(bad_option(*a)), BadInput),
])
def test_every_package_check_is_the_one_check(raise_it, error):
    with pytest.raises(error) as e:
        raise_it("n_modes", 3, "an integer 5 <= N <= 50")
    assert str(e.value) == not_allowed("n_modes", 3, "an integer 5 <= N <= 50")
    if error is ModalDataError:  # and keeps its key, reason and file
        assert (e.value.key, e.value.reason, e.value.file) == ("n_modes", "3 is not allowed; allowed: an integer "
                                                                           "5 <= N <= 50", None)
    fem.errors.require(True, "n_modes", 3, "anything")  # no raise when ok


def test_failed_integration_is_a_computation_error(monkeypatch):
    class Failing:  # a scipy OdeSolver whose first step fails
        def __init__(self, fun, t0, y0, t_bound, **options):
            self.t, self.y, self.status, self.step_size = t0, y0, "running", None

        def step(self):
            self.status = "failed"
            return "Required step size is less than spacing between numbers."
    monkeypatch.setattr(scipy.integrate, "DOP853", Failing)
    with pytest.raises(IntegrationError, match="DOP853 failed at t = 0 s: Required step size") as e:
        simulate(thesis_plant(0.0), None, duration_s=1.0, n_output=3, method="DOP853")
    assert isinstance(e.value, ComputationError) and not isinstance(e.value, InputError)


@pytest.mark.parametrize("script, timeout, match", [
    ("echo ' *ERROR in input'; exit 1", 60.0, "ccx failed"),
    ("sleep 5", 0.2, "ccx ran longer than 0.2 s"),
])
def test_failed_ccx_is_a_computation_error(tmp_path, monkeypatch, script, timeout, match):
    fake = tmp_path / "bin" / "ccx"
    fake.parent.mkdir()
    fake.write_text(f"#!/bin/sh\n{script}\n")
    fake.chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake.parent}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setattr(fem.calculix_check, "export_calculix", lambda *args: None)
    with pytest.raises(CalculiXError, match=match) as e:
        fem.calculix_check.run_ccx(None, tmp_path, 3, timeout=timeout)
    assert isinstance(e.value, ComputationError)

