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
