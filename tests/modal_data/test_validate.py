"""The checks: every corruption of a good written set is refused with a message naming file,
key and reason; validate() lists all findings; the fixture itself obeys Eq 12–13; MAC and the
mode sign rule."""

import dataclasses
import io
import json
import re

import numpy as np
import pytest

from modal_data import ModalDataError, apply_mode_sign_rule, fix_mode_signs, mac, mode_signs, read_modal_set
from modal_data.io import npz_bytes
from modal_data.validate import array_contents, sha256, validate
from tests.fixtures.modal_sets import rigid_field


def edit_json(path, change):
    doc = json.loads(path.read_text(encoding="utf-8"))
    change(doc)
    path.write_text(json.dumps(doc), encoding="utf-8")  # NaN allowed here on purpose


def edit_npz(path, change, pickled=False):
    """Rewrite the npz with ``change(arrays)`` applied and make the JSON's checksum and
    contents list match, so the array checks (not the checksum) must catch it."""
    npz = path.with_suffix(".npz")
    with np.load(npz) as f:
        arrays = {k: f[k] for k in f.files}
    change(arrays)
    if pickled:
        np.savez(npz, **arrays)  # object arrays go in pickled
    else:
        npz.write_bytes(npz_bytes(arrays))

    def fix(doc):
        doc["arrays"]["sha256"] = sha256(npz.read_bytes())
        if not pickled:
            doc["arrays"]["contents"] = array_contents(arrays)
    edit_json(path, fix)


def _swap_first_two(doc):
    for k in ("frequencies_hz", "omega_rad_s", "generalized_stiffness"):
        doc[k][0], doc[k][1] = doc[k][1], doc[k][0]


def _negate_first(doc):
    doc["frequencies_hz"][0] *= -1.0
    doc["omega_rad_s"][0] *= -1.0


def _set(*keys_value):
    *keys, value = keys_value

    def change(doc):
        node = doc
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value(node[keys[-1]]) if callable(value) else value
    return change


def _flip_byte(path):
    npz = path.with_suffix(".npz")
    data = bytearray(npz.read_bytes())
    data[len(data) // 2] ^= 0xFF
    npz.write_bytes(bytes(data))


def _npy_instead_of_npz(path):
    """A bare .npy array in place of the npz, with the JSON's checksum made to match it."""
    npz = path.with_suffix(".npz")
    buf = io.BytesIO()
    np.save(buf, np.zeros(3))
    npz.write_bytes(buf.getvalue())
    edit_json(path, _set("arrays", "sha256", sha256(buf.getvalue())))


# (id, corrupt(json_path), file suffix named in the message, key, reason pattern)
CORRUPTIONS = [
    ("schema_newer", lambda p: edit_json(p, _set("schema", "version", 2)), "json", "schema.version", "newer than the supported"),
    ("schema_unknown", lambda p: edit_json(p, _set("schema", "name", "other.format")), "json", "schema.name", "expected 'brm.modal_set'"),
    ("missing_key", lambda p: edit_json(p, lambda d: d.pop("omega_rad_s")), "json", "omega_rad_s", "is missing"),
    ("missing_json", lambda p: p.unlink(), "json", "<file>", "does not exist"),
    ("bad_json", lambda p: p.write_bytes(p.read_bytes()[:-40]), "json", "<file>", "cannot be read as UTF-8 JSON"),
    ("missing_npz", lambda p: p.with_suffix(".npz").unlink(), "npz", "arrays.file", "does not exist"),
    ("checksum", _flip_byte, "npz", "arrays.sha256", "checksum mismatch"),
    ("npy_not_npz", _npy_instead_of_npz, "npz", "arrays.file", "not a readable npz archive .*single .npy"),
    ("stale_vtu", lambda p: p.with_suffix(".vtu").write_bytes(p.with_suffix(".vtu").read_bytes() + b" "), "vtu",
     "exports.vtu.sha256", "checksum mismatch"),
    ("contents_declared", lambda p: edit_json(p, lambda d: d["arrays"]["contents"][1].update(shape=[9, 9, 9])), "npz",
     "arrays.contents", "declares"),
    ("pickled_array", lambda p: edit_npz(p, lambda a: a.update(phi_E=np.array([None, 1.0], dtype=object)), pickled=True),
     "npz", "arrays.contents", "without pickle"),
    ("M_AE_shape", lambda p: edit_json(p, _set("M_AE", lambda m: [r[:5] for r in m])), "json", "M_AE", r"shape \(4, 5\), expected \(4 × 6\)"),
    ("M_AR_shape", lambda p: edit_json(p, _set("M_AR", lambda m: [r[:5] for r in m[:5]])), "json", "M_AR", r"expected \(6 × 6\)"),
    ("phi_E_shape", lambda p: edit_npz(p, lambda a: a.update(phi_E=a["phi_E"][:, :5])), "npz", "phi_E",
     r"shape \(4, 5, 6\); expected \(4, 6, 6\)"),
    ("phi_R_rows", lambda p: edit_npz(p, lambda a: a.update(phi_R=a["phi_R"][:5])), "npz", "phi_R", r"expected \(6, 6, 6\)"),
    ("cells_out_of_range", lambda p: edit_npz(p, lambda a: a.update(cells=a["cells"] + 1)), "npz", "cells", r"span \[1, 6\]"),
    ("nan_in_json", lambda p: edit_json(p, _set("frequencies_hz", lambda f: f[:1] + [float("nan")] + f[2:])), "json",
     "frequencies_hz", "NaN/Inf at index 1"),
    ("null_in_json", lambda p: edit_json(p, _set("generalized_mass", lambda m: m[:3] + [None])), "json",
     "generalized_mass", "not a rectangular array of numbers"),
    ("not_an_object", lambda p: p.write_text("[]"), "json", "<root>", "expected a JSON object"),
    ("inf_in_npz", lambda p: edit_npz(p, lambda a: a["phi_R"].__setitem__((0, 1, 0), np.inf)), "npz", "phi_R", "NaN/Inf"),
    ("frequency_negative", lambda p: edit_json(p, _negate_first), "json", "frequencies_hz", "must be positive"),
    ("not_ascending", lambda p: edit_json(p, _swap_first_two), "json", "frequencies_hz", "not ascending: mode 2"),
    ("omega", lambda p: edit_json(p, _set("omega_rad_s", lambda w: w[:2] + [w[2] * (1 + 1e-9)] + w[3:])), "json",
     "omega_rad_s", r"mode 3: .* ≠ 2π·frequencies_hz"),
    ("M_AR_asymmetric", lambda p: edit_json(p, lambda d: d["M_AR"][0].__setitem__(1, 1.0)), "json", "M_AR", "not symmetric"),
    ("M_AR_indefinite", lambda p: edit_json(p, lambda d: d["M_AR"][5].__setitem__(5, -30.0)), "json", "M_AR",
     "not positive definite"),
    ("M_AR_null_for_fem", lambda p: edit_json(p, _set("M_AR", None)), "json", "M_AR", "FE set carries"),
    ("generalized_mass", lambda p: edit_json(p, _set("generalized_mass", lambda m: [1.001] + m[1:])), "json",
     "generalized_mass", "mode 1: 1.001 ≠ 1"),
    ("generalized_stiffness", lambda p: edit_json(p, _set("generalized_stiffness", lambda k: [x * 1.01 for x in k])),
     "json", "generalized_stiffness", "≠ ω²"),
    ("effective_mass_exceeds", lambda p: edit_json(p, _set("M_AE", lambda m: [[3.0 * x for x in r] for r in m])), "json",
     "M_AE", "Σ effective mass exceeds M_AR"),
    ("effective_fraction_edited", lambda p: edit_json(p, lambda d: d["effective_mass_fraction"]["per_mode"][0].__setitem__(0, 0.5)),
     "json", "effective_mass_fraction.per_mode", "differs from M_AE²/diag"),
    ("units", lambda p: edit_json(p, _set("units", "frequencies_hz", "rad/s")), "json", "units.frequencies_hz",
     "this reader knows only 'Hz'"),
    ("conventions", lambda p: edit_json(p, _set("conventions", "normalization", "max component = 1")), "json",
     "conventions.normalization", "knows only"),
    ("source", lambda p: edit_json(p, _set("source", "nastran")), "json", "source", r"allowed: \['fem', 'thesis', 'op4', 'dmig', 'mat', 'extse'\]"),
    ("model", lambda p: edit_json(p, _set("model", "membrane")), "json", "model", "mesh.family is .beam."),
    ("dofs_per_node", lambda p: edit_json(p, _set("mesh", "dofs_per_node", 3)), "npz", "phi_E",
     r"shape \(4, 6, 6\); expected \(4, 6, 3\)"),
    ("columns", lambda p: edit_json(p, _set("coupling", "columns", ["tx", "ty", "tz", "rx", "ry", "qz"])), "json",
     "coupling.columns", "subset of"),
    ("frame", lambda p: edit_json(p, _set("coupling", "frame", "inertial")), "json", "coupling.frame", "allowed"),
    ("name_vs_file", lambda p: edit_json(p, _set("name", "receiver.beam")), "json", "name", "a set is <name>.json"),
    ("mode_sign_rule", lambda p: edit_npz(p, lambda a: a["phi_E"].__setitem__(0, -a["phi_E"][0])), "npz", "phi_E",
     "mode 1 violates conventions.mode_sign_rule"),
    ("mode_types", lambda p: edit_json(p, _set("mode_types", ["bending_t1"])), "json", "mode_types", "expected 4"),
]


@pytest.mark.parametrize("corrupt, suffix, key, reason", [c[1:] for c in CORRUPTIONS], ids=[c[0] for c in CORRUPTIONS])
def test_corrupted_set_is_refused(written_fe_set, corrupt, suffix, key, reason):
    corrupt(written_fe_set)
    with pytest.raises(ModalDataError) as info:
        read_modal_set(written_fe_set)
    err = info.value
    assert isinstance(err, ValueError)
    assert err.file == str(written_fe_set.with_suffix(f".{suffix}"))
    assert err.key == key
    assert str(err).startswith(f"{err.file}: {key}: ")
    assert re.search(reason, err.reason), err.reason
    # validate() reports the same first error, without raising
    errors = [f for f in validate(written_fe_set) if f.severity == "error"]
    assert (errors[0].file, errors[0].key, errors[0].reason) == (err.file, err.key, err.reason)


def test_good_set_has_no_findings(written_fe_set):
    assert validate(written_fe_set) == []


def test_validate_reports_all_findings(written_fe_set):
    def several(doc):
        doc["omega_rad_s"][1] *= 1.0 + 1e-10  # > 1e-12, yet ω² within 1e-8
        doc["units"]["M_AR"] = "lb"
        doc["M_AR"][0][1] += 1.0
        doc["checks"]["unit_modal_mass"]["passed"] = False
        doc["extra"] = 1
    edit_json(written_fe_set, several)
    findings = validate(written_fe_set)
    by_key = {f.key: f.severity for f in findings}
    assert by_key == {"omega_rad_s": "error", "units.M_AR": "error", "M_AR": "error",
                      "checks.unit_modal_mass": "warning", "extra": "warning", "content_sha256": "error"}
    assert all(str(f).startswith(f"{f.severity}: {written_fe_set}: {f.key}: ") for f in findings)


def test_fixture_obeys_eq12_eq13(fe_set):
    """Rigid attachment: Φ_R are the rigid motions about A; Σ effective mass ≤ M_AR; total mass."""
    phi_R = fe_set.shapes.phi_R.reshape(6, -1).T
    assert np.allclose(phi_R, rigid_field(fe_set.shapes.points), atol=1e-9)
    assert np.allclose(np.diag(fe_set.M_AR)[:3], 6 * 50.0)
    residual = fe_set.M_AR - fe_set.M_AE.T @ fe_set.M_AE
    assert np.linalg.eigvalsh(residual)[0] > 0.0
    assert np.all(fe_set.effective_mass_fraction["cumulative"][-1] < 1.0)
    assert np.allclose(fe_set.generalized_mass, 1.0, rtol=1e-12)


def test_mac_identities():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(4, 5, 6))
    m = mac(a, a)
    assert np.allclose(np.diag(m), 1.0) and np.all((m >= 0) & (m <= 1 + 1e-12))
    assert np.allclose(mac(a, -3.0 * a[::-1]), m[:, ::-1])  # scale and sign blind
    assert np.allclose(mac(np.array([[1.0, 0.0]]), np.array([[1.0, 1.0], [0.0, 2.0]])), [[0.5, 0.0]])
    with pytest.raises(ModalDataError, match="b.shape"):
        mac(a, a[:, :4])
    with pytest.raises(ModalDataError, match="zero mode"):
        mac(np.zeros((1, 3)), a.reshape(4, -1)[:, :3])


def test_mode_sign_rule():
    phi = np.array([[-1.0, 1.0, 0.5], [0.2, -3.0, 1.0], [1.0, -(1.0 + 1e-9), 0.0], [0.0, 0.0, 0.0]])
    fixed = fix_mode_signs(phi)
    # exact tie and near tie (within 1e-6): the lowest index decides; an all-zero mode stays
    assert np.array_equal(fixed, [[1.0, -1.0, -0.5], [-0.2, 3.0, -1.0], [1.0, -(1.0 + 1e-9), 0.0], [0.0, 0.0, 0.0]])
    assert np.array_equal(fix_mode_signs(fixed), fixed)
    assert np.array_equal(fix_mode_signs(phi.T, mode_axis=1), fixed.T)
    assert np.array_equal(mode_signs(phi), [-1.0, -1.0, 1.0, 1.0])


def test_apply_mode_sign_rule_flips_M_AE_rows_with_their_modes(fe_set):
    signs = np.array([-1.0, 1.0, -1.0, 1.0])
    flipped = dataclasses.replace(fe_set, M_AE=fe_set.M_AE * signs[:, None],
                                  shapes=dataclasses.replace(fe_set.shapes, phi_E=fe_set.shapes.phi_E * signs[:, None, None]))
    back = apply_mode_sign_rule(flipped)
    assert np.array_equal(back.M_AE, fe_set.M_AE) and np.array_equal(back.shapes.phi_E, fe_set.shapes.phi_E)
