"""Layout TOML: the default satisfies the thesis; bad layouts name the key."""

import numpy as np
import pytest

from brm_dyn.errors import BrmDynError, LayoutError
from brm_dyn.spacecraft.layout import layout_from_dict, load_layout
from brm_dyn.freefree.thesis_case import figure11_rigid_bodies

GOOD = {"com_tolerance_m": 1e-4, "gimbal": {"axis": "t1"},
        "transmitter": {"origin_m": [-0.9003420957868203, 0.0, -2.0], "attachment_m": [0, 0, 0]},
        "receiver": {"origin_m": [2.0996579042131795, 0.0, -2.0]}}


def test_default_layout_puts_b_star_at_origin_and_receiver_cm_on_t1():
    layout = load_layout()
    rigid = figure11_rigid_bodies()
    b_star = layout.check_centre_of_mass(rigid)
    assert np.linalg.norm(b_star) < 1e-5
    r_rho = layout.cm_position("receiver", rigid["receiver"])
    r_tau = layout.cm_position("transmitter", rigid["transmitter"])
    assert abs(r_rho[1]) < 1e-12 and abs(r_rho[2]) < 1e-12
    assert r_rho[0] - r_tau[0] == pytest.approx(3.0, abs=1e-12)
    # the receiver (|x − x_ρ| ≤ OD/2 for any α) clears the transmitter
    assert r_rho[0] - r_tau[0] > 2.360


def test_user_toml_round_trip(tmp_path):
    p = tmp_path / "mine.toml"
    p.write_text('[transmitter]\norigin_m = [-0.9003420957868203, 0.0, -2.0]\n'
                 '[receiver]\norigin_m = [2.0996579042131795, 0.0, -2.0]\n')
    layout = load_layout(p)
    assert layout.source == str(p)
    np.testing.assert_array_equal(layout.receiver.attachment_m, np.zeros(3))
    layout.check_centre_of_mass(figure11_rigid_bodies())


@pytest.mark.parametrize("mutate, key", [
    (lambda d: d.update(wheel={"origin_m": [0, 0, 0]}), "wheel"),
    (lambda d: d["transmitter"].update(origin_m=[0.0, float("nan"), 0.0]), "transmitter.origin_m"),
    (lambda d: d["receiver"].pop("origin_m"), "receiver.origin_m"),
    (lambda d: d["receiver"].update(origin_m=[1.0, 2.0]), "receiver.origin_m"),
    (lambda d: d["receiver"].update(spin=1.0), "receiver.spin"),
    (lambda d: d.pop("transmitter"), "[transmitter]"),
    (lambda d: d["gimbal"].update(axis="t2"), "gimbal.axis"),
    (lambda d: d.update(com_tolerance_m=-1.0), "com_tolerance_m"),
])
def test_bad_layouts_name_the_key(mutate, key):
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in GOOD.items()}
    mutate(data)
    with pytest.raises(LayoutError, match=key.replace("[", r"\[").replace("]", r"\]")):
        layout_from_dict(data)


def test_b_star_not_at_origin_and_receiver_off_axis():
    rigid = figure11_rigid_bodies()
    shifted = {**GOOD, "transmitter": {"origin_m": [-0.8, 0.0, -2.0]}}
    with pytest.raises(LayoutError, match="transmitter.origin_m / receiver.origin_m"):
        layout_from_dict(shifted).check_centre_of_mass(rigid)
    off_axis = {**GOOD, "receiver": {"origin_m": [2.0996579042131795, 0.3, -2.0]}}
    with pytest.raises(LayoutError, match="receiver.origin_m"):
        layout_from_dict(off_axis).check_centre_of_mass(rigid)


def test_layout_error_is_value_error(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[transmitter\n")
    with pytest.raises(BrmDynError):
        load_layout(p)
    with pytest.raises(ValueError, match="layout path"):
        load_layout(tmp_path / "missing.toml")
