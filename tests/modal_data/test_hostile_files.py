"""Hostile modal files: whatever a file holds, ``validate()`` returns findings and never
raises, and ``read_modal_set`` / ``read_collection`` raise only ModalDataError with a one-line
message. Crafted JSON (depth, huge numbers, duplicate keys, wrong types at every key, bytes
that are not UTF-8), crafted npz (headers claiming huge arrays, a compressed bomb, pickled or
foreign members), and property-based fuzzing of both."""

import io
import json
import zipfile

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from modal_data import ModalDataError, read_collection, read_modal_set, write_collection
from brm_kernel.safe_read import MAX_COMPRESSION_RATIO, MAX_INT_DIGITS, MAX_JSON_DEPTH
from modal_data.validate import REQUIRED_KEYS, sha256, validate


def _refused(path, key=None, reason=None):
    """validate() has an error finding (with ``key``/``reason`` if given); the reader raises
    ModalDataError with one line naming the same."""
    findings = validate(path)
    errors = [f for f in findings if f.severity == "error"]
    assert errors, findings
    with pytest.raises(ModalDataError) as info:
        read_modal_set(path)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(str(info.value.file))
    if key is not None:
        assert info.value.key == key, msg
    if reason is not None:
        assert reason in msg, msg
    return info.value


def _edit(path, change):
    doc = json.loads(path.read_text(encoding="utf-8"))
    change(doc)
    path.write_text(json.dumps(doc), encoding="utf-8")


HOSTILE_VALUES = {
    "null": None, "text": "x", "huge_float": 1e308, "empty_list": [], "object": {"a": {"b": [1, "2", None]}},
    "bool": True,
}


@pytest.mark.parametrize("value", list(HOSTILE_VALUES.values()), ids=list(HOSTILE_VALUES))
@pytest.mark.parametrize("key", REQUIRED_KEYS)
def test_any_value_at_any_key_is_a_finding_not_a_crash(written_fe_set, key, value):
    _edit(written_fe_set, lambda d: d.__setitem__(key, value))
    _refused(written_fe_set)


@pytest.mark.parametrize("text, key, reason", [
    ("[" * (MAX_JSON_DEPTH + 1) + "]" * (MAX_JSON_DEPTH + 1), "<file>", "nested 33 deep"),
    ("[" * 200000 + "]" * 200000, "<file>", "nested 200000 deep"),
    ('{"a": 1, "a": 2}', "<file>", "duplicate key 'a'"),
    ('{"M_AR": ' + "9" * (MAX_INT_DIGITS + 1) + "}", "<file>", "integer of 20 digits"),
    ('{"M_AR": ' + "9" * 5000 + "}", "<file>", "integer of 5000 digits"),
    ("{\"name\": \"\\ud800\"", "<file>", "not valid JSON"),
    ("", "<file>", "not valid JSON"),
    ("1e999", "<root>", "expected a JSON object"),
    ('"just a string"', "<root>", "expected a JSON object"),
])
def test_crafted_json_is_refused(written_fe_set, text, key, reason):
    written_fe_set.write_text(text, encoding="utf-8")
    _refused(written_fe_set, key, reason)


@pytest.mark.parametrize("data, reason", [
    (b"\xff\xfe{}", "not UTF-8"),
    (b"\x00" * 64, "not valid JSON"),
])
def test_bytes_that_are_not_json_text(written_fe_set, data, reason):
    written_fe_set.write_bytes(data)
    _refused(written_fe_set, "<file>", reason)


def test_duplicate_key_in_a_real_set_is_refused(written_fe_set):
    text = written_fe_set.read_text(encoding="utf-8")
    written_fe_set.write_text(text.replace('"body": "transmitter"', '"body": "transmitter", "body": "receiver"', 1),
                              encoding="utf-8")
    _refused(written_fe_set, "<file>", "duplicate key 'body'")


def test_huge_numbers_inside_arrays(written_fe_set):
    _edit(written_fe_set, lambda d: d["M_AR"][0].__setitem__(0, 1e308))
    _refused(written_fe_set)
    _edit(written_fe_set, lambda d: d["M_AE"][0].__setitem__(0, 10**18))
    _refused(written_fe_set)


# ------------------------------------------------------------------------------ crafted npz


def _npy(shape, dtype="<f8", data=b""):
    header = {"descr": dtype, "fortran_order": False, "shape": shape}
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, header)
    return buf.getvalue() + data


def _zip(members: dict, compression=zipfile.ZIP_STORED) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return buf.getvalue()


def _replace_npz(json_path, data: bytes):
    npz = json_path.with_suffix(".npz")
    npz.write_bytes(data)
    _edit(json_path, lambda d: d["arrays"].__setitem__("sha256", sha256(data)))


def _real_members(json_path) -> dict:
    with zipfile.ZipFile(json_path.with_suffix(".npz")) as zf:
        return {n: zf.read(n) for n in zf.namelist()}


@pytest.mark.parametrize("case, reason", [
    ("claims_huge_shape", "header claims shape (1000000, 1000000, 6)"),
    ("claims_more_data", "but the member holds"),
    ("object_dtype", "without pickle"),
    ("not_npy_member", "not a top-level .npy array"),
    ("nested_member", "not a top-level .npy array"),
    ("bad_header", "not a readable .npy header"),
    ("bomb", f"more than {MAX_COMPRESSION_RATIO}:1"),
    ("truncated", "not a readable npz archive"),
    ("empty", "not a readable npz archive"),
])
def test_crafted_npz_is_refused_before_allocation(written_fe_set, case, reason):
    members = _real_members(written_fe_set)
    if case == "claims_huge_shape":
        members["phi_E.npy"] = _npy((10**6, 10**6, 6))
    elif case == "claims_more_data":
        members["phi_E.npy"] = _npy((4, 6, 6), data=b"\0" * 64)
    elif case == "object_dtype":
        members["phi_E.npy"] = _npy((2,), dtype="|O", data=b"\0" * 16)
    elif case == "not_npy_member":
        members["evil.py"] = b"print('hi')"
    elif case == "nested_member":
        members["../phi_E.npy"] = members["phi_E.npy"]
    elif case == "bad_header":
        members["phi_E.npy"] = b"\x93NUMPY\x01\x00\x10\x00{'descr': oops}\n"
    if case == "bomb":
        data = _zip({**members, "phi_E.npy": _npy((2_500_000,), data=b"\0" * 20_000_000)}, zipfile.ZIP_DEFLATED)
    elif case == "truncated":
        data = _zip(members)[:200]
    elif case == "empty":
        data = b""
    else:
        data = _zip(members)
    _replace_npz(written_fe_set, data)
    err = _refused(written_fe_set, reason=reason)
    assert err.file == str(written_fe_set.with_suffix(".npz"))


def test_compressed_npz_within_limits_is_read(written_fe_set):
    """np.savez_compressed output (a foreign writer) passes the safe reader."""
    members = _real_members(written_fe_set)
    _replace_npz(written_fe_set, _zip(members, zipfile.ZIP_DEFLATED))
    findings = validate(written_fe_set)
    assert not [f for f in findings if f.severity == "error" and f.key.startswith("arrays")], findings


# ------------------------------------------------------------------------------ collections


@pytest.fixture
def collection(tmp_path, thesis_sets):
    return write_collection(tmp_path / "thesis.json", "test", thesis_sets)


@pytest.mark.parametrize("text, reason", [
    ("[]", "expected a JSON object"),
    ('{"schema": 1, "schema": 2}', "duplicate key 'schema'"),
    ("[" * 100 + "]" * 100, "nested 100 deep"),
    ('{"schema": {"name": "brm.modal_collection", "version": 1}, "sets": {"a": 3}}', "sets.a"),
    ('{"schema": {"name": "brm.modal_collection", "version": 1}, "sets": {"a": {"file": "../x.json"}}}', "sets.a"),
    ('{"schema": {"name": "brm.modal_collection", "version": 1}, "sets": []}', "missing or empty"),
    (b"\xff", "not UTF-8"),
])
def test_hostile_collection_is_refused(collection, text, reason):
    if isinstance(text, bytes):
        collection.write_bytes(text)
    else:
        collection.write_text(text)
    with pytest.raises(ModalDataError) as info:
        read_collection(collection)
    assert reason in str(info.value) and "\n" not in str(info.value)


# ---------------------------------------------------------------------------------- fuzzing

def _never_crashes(path) -> list:
    """validate() returns a list and read_modal_set raises nothing but a one-line ModalDataError."""
    findings = validate(path)
    assert isinstance(findings, list)
    try:
        read_modal_set(path)
    except ModalDataError as e:
        assert "\n" not in str(e)
    return findings


FUZZ = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


@FUZZ
@given(edits=st.lists(st.tuples(st.integers(min_value=0), st.integers(min_value=0, max_value=255),
                                st.sampled_from(["flip", "insert", "delete"])), min_size=1, max_size=8))
def test_fuzzed_json_bytes(written_fe_set, edits):
    original = written_fe_set.read_bytes()
    data = bytearray(original)
    for pos, byte, op in edits:
        i = pos % max(len(data), 1)
        if op == "flip" and data:
            data[i] ^= byte or 1
        elif op == "insert":
            data.insert(i, byte)
        elif data:
            del data[i]
    written_fe_set.write_bytes(bytes(data))
    try:
        findings = _never_crashes(written_fe_set)
        if not [f for f in findings if f.severity == "error"]:  # accepted: only the layout changed
            assert json.loads(bytes(data)) == json.loads(original), "an edited set was accepted"
    finally:
        written_fe_set.write_bytes(original)


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=5),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=4), children, max_size=4),
    max_leaves=12)


@FUZZ
@given(key=st.sampled_from(REQUIRED_KEYS), value=JSON_VALUES)
def test_fuzzed_json_values(written_fe_set, key, value):
    original = written_fe_set.read_bytes()
    try:
        _edit(written_fe_set, lambda d: d.__setitem__(key, value))
        _never_crashes(written_fe_set)
    finally:
        written_fe_set.write_bytes(original)


@FUZZ
@given(edits=st.lists(st.tuples(st.integers(min_value=0), st.integers(min_value=1, max_value=255)),
                      min_size=1, max_size=6))
def test_fuzzed_npz_bytes(written_fe_set, edits):
    npz = written_fe_set.with_suffix(".npz")
    original_npz, original_json = npz.read_bytes(), written_fe_set.read_bytes()
    data = bytearray(original_npz)
    for pos, byte in edits:
        data[pos % len(data)] ^= byte
    try:
        _replace_npz(written_fe_set, bytes(data))  # the checksum made to match: the parser must cope
        _never_crashes(written_fe_set)
    finally:
        npz.write_bytes(original_npz)
        written_fe_set.write_bytes(original_json)


# ------------------------------------------- issue 22 item 7: checks that an edit cannot switch off

def _resealed(path, change):
    """Edit the JSON and recompute its content_sha256: only the cross-checks can catch it."""
    from modal_data.validate import content_digest

    def edit(d):
        change(d)
        d["content_sha256"] = content_digest(d)
    _edit(path, edit)


def _scale_mass(d, factor=1.5):
    """M_AR × factor with the effective-mass fractions made to match it."""
    from modal_data import effective_mass_fraction
    m_ar = np.asarray(d["M_AR"]) * factor
    d["M_AR"] = m_ar.tolist()
    d["effective_mass_fraction"] = {k: v.tolist() for k, v in
                                    effective_mass_fraction(np.asarray(d["M_AE"]), m_ar).items()}


@pytest.mark.parametrize("switch_off, key", [
    (lambda d: d["material"].__setitem__("density", None), "material.density"),
    (lambda d: d["material"].__setitem__("density", "233"), "material.density"),
    (lambda d: d.__setitem__("geometry", {}), "geometry.inner_diameter"),
    (lambda d: d["geometry"].pop("length"), "geometry.length"),
    (lambda d: d["geometry"].__setitem__("outer_diameter", -1.0), "geometry.outer_diameter"),
])
def test_a_malformed_input_fails_the_mass_check_instead_of_skipping_it(written_fe_set, switch_off, key):
    """M_AR × 1.5 read back with no error once density was null or geometry emptied."""
    _resealed(written_fe_set, lambda d: (_scale_mass(d), switch_off(d)))
    _refused(written_fe_set, key=key, reason="finite number > 0")


def test_the_resealed_mass_edit_alone_is_refused(written_fe_set):
    _resealed(written_fe_set, _scale_mass)
    _refused(written_fe_set, key="M_AR", reason="differs from density × annulus volume")


def test_one_unknown_mode_type_does_not_switch_off_the_type_check(written_fe_set):
    """One unknown type used to turn the type check off for every mode."""
    doc = json.loads(written_fe_set.read_text())
    wrong = next(t for t in ("axial", "torsion") if t != doc["mode_types"][1])

    def change(d):
        d["mode_types"][0], d["mode_types"][1] = "mystery", wrong
    _resealed(written_fe_set, change)
    _refused(written_fe_set, key="mode_types", reason="mode 1 is stored as 'mystery'")
    _resealed(written_fe_set, lambda d: d["mode_types"].__setitem__(0, doc["mode_types"][0]))
    _refused(written_fe_set, key="mode_types", reason=f"mode 2 is stored as {wrong!r}")


def _consistent_frequency_edit(d):
    f = np.asarray(d["frequencies_hz"]) * 1.01
    d["frequencies_hz"], d["omega_rad_s"] = f.tolist(), (2 * np.pi * f).tolist()
    d["generalized_stiffness"] = ((2 * np.pi * f) ** 2).tolist()


def _consistent_coupling_edit(d):
    from modal_data import effective_mass_fraction
    m_ae = np.asarray(d["M_AE"]) * 0.9
    d["M_AE"] = m_ae.tolist()
    d["effective_mass_fraction"] = {k: v.tolist() for k, v in
                                    effective_mass_fraction(m_ae, np.asarray(d["M_AR"])).items()}


@pytest.mark.parametrize("change", [_consistent_frequency_edit, _consistent_coupling_edit])
def test_a_consistent_edit_disagrees_with_the_csv_and_vtu(written_fe_set, change):
    """Frequencies or M_AE edited consistently (the JSON's own checks pass) were accepted although
    the checksummed CSV/VTU beside them disagree."""
    _resealed(written_fe_set, change)
    _refused(written_fe_set, key="exports.csv", reason="disagrees with the JSON")
    assert "exports.vtu" in {f.key for f in validate(written_fe_set)} or change is _consistent_coupling_edit


def test_a_consistent_shape_edit_disagrees_with_the_vtu(written_fe_set):
    """phi_E edited in the npz, its checksum and the content checksum recomputed."""
    npz = written_fe_set.with_suffix(".npz")
    with np.load(npz) as f:
        arrays = {k: f[k] for k in f.files}
    arrays["phi_E"] = arrays["phi_E"] * 1.0001
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    npz.write_bytes(buf.getvalue())
    _resealed(written_fe_set, lambda d: d["arrays"].__setitem__("sha256", sha256(buf.getvalue())))
    _refused(written_fe_set, key="exports.vtu", reason="points or shapes")


TYPE_CONFUSION = [None, [], {}, "x", 1, True, -1.5, [[1]], [None], ["x"], {"a": 1}]


def _paths(node, prefix=()):
    """Every key path of the document, descending into dicts and the first element of lists."""
    if isinstance(node, dict):
        for k, v in node.items():
            yield prefix + (k,)
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list) and node:
        yield prefix + (0,)
        yield from _paths(node[0], prefix + (0,))


def test_type_confusion_at_every_key_path_is_a_finding_not_a_crash(written_fe_set):
    """Every value of TYPE_CONFUSION at every key path, the content checksum resealed: never an
    exception inside the checks (the fuzz reached 20, e.g. "model": [] → unhashable type)."""
    from modal_data.validate import content_digest
    original = json.loads(written_fe_set.read_text())
    crashes = []
    for path in _paths(original):
        if path[0] == "content_sha256":
            continue
        for value in TYPE_CONFUSION:
            doc = dict(original)
            node = doc
            for k in path[:-1]:  # a copy of each container on the path: the original stays as read
                node[k] = dict(node[k]) if isinstance(node[k], dict) else list(node[k])
                node = node[k]
            node[path[-1]] = value
            doc["content_sha256"] = content_digest(doc)
            written_fe_set.write_text(json.dumps(doc))
            crashes += [(path, value, f.reason) for f in validate(written_fe_set) if f.key == "<checker>"]
    assert not crashes, crashes[:5]
