"""Writing and reading modal sets: exact round trip, deterministic bytes, atomicity."""

import dataclasses
import os

import numpy as np
import pytest

from modal_data import ModalDataError, read_modal_set, write_modal_set
from modal_data.validate import validate

SET_FILES = ("json", "npz", "vtu", "csv")


def assert_arrays_identical(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def assert_sets_identical(a, b):
    """Bit-identical arrays, equal metadata (free dicts compare as JSON data)."""
    for f in ("name", "body", "model", "source", "mode_types", "coupling", "geometry", "material", "mesh",
              "attachment", "checks", "provenance"):
        assert getattr(a, f) == getattr(b, f), f
    for f in ("frequencies_hz", "generalized_mass", "generalized_stiffness", "M_AE"):
        assert_arrays_identical(getattr(a, f), getattr(b, f))
    assert (a.M_AR is None) == (b.M_AR is None)
    if a.M_AR is not None:
        assert_arrays_identical(a.M_AR, b.M_AR)
    assert sorted(a.effective_mass_fraction) == sorted(b.effective_mass_fraction)
    for k in a.effective_mass_fraction:
        assert_arrays_identical(a.effective_mass_fraction[k], b.effective_mass_fraction[k])
    assert (a.shapes is None) == (b.shapes is None)
    if a.shapes is not None:
        assert a.shapes.cell_type == b.shapes.cell_type
        for f in ("points", "cells", "phi_E", "phi_R"):
            assert_arrays_identical(getattr(a.shapes, f), getattr(b.shapes, f))


def set_bytes(json_path):
    return {ext: json_path.with_suffix(f".{ext}").read_bytes() for ext in SET_FILES
            if json_path.with_suffix(f".{ext}").exists()}


def test_round_trip_is_bit_identical(tmp_path, fe_set):
    path = write_modal_set(tmp_path / f"{fe_set.name}.json", fe_set)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(f"{fe_set.name}.{e}" for e in SET_FILES)
    back = read_modal_set(path)
    assert_sets_identical(fe_set, back)


def test_same_set_written_twice_is_byte_identical(tmp_path, fe_set):
    first = set_bytes(write_modal_set(tmp_path, fe_set))
    (tmp_path / "other").mkdir()
    second = set_bytes(write_modal_set(tmp_path / "other", fe_set))
    again = set_bytes(write_modal_set(tmp_path, fe_set))
    assert sorted(first) == sorted(SET_FILES)
    assert first == second == again


def test_rewritten_from_read_is_byte_identical(tmp_path, fe_set):
    path = write_modal_set(tmp_path, fe_set)
    (tmp_path / "b").mkdir()
    assert set_bytes(path) == set_bytes(write_modal_set(tmp_path / "b", read_modal_set(path)))


@pytest.mark.parametrize("body", ["transmitter", "receiver"])
def test_thesis_set_round_trip(tmp_path, thesis_sets, body):
    ms = thesis_sets[body]
    path = write_modal_set(tmp_path, ms)
    assert [p.name for p in tmp_path.iterdir()] == [f"{body}.thesis.json"]  # no array file
    back = read_modal_set(path)
    assert_sets_identical(ms, back)
    assert back.M_AR is None and back.shapes is None and back.coupling.columns == ("rx", "ry", "rz")
    findings = validate(path)
    assert [f.severity for f in findings] == ["info"]
    assert findings[0].key == "M_AR" and "cannot be evaluated" in findings[0].reason


def test_tuples_and_numpy_scalars_in_metadata_come_back_as_json(tmp_path, fe_set):
    ms = dataclasses.replace(fe_set, mesh={"counts": (3, 4), "n_dof": np.int64(36), "h": np.float64(0.5)})
    back = read_modal_set(write_modal_set(tmp_path, ms))
    assert back.mesh == {"counts": [3, 4], "n_dof": 36, "h": 0.5}


def test_lists_in_place_of_arrays_are_stored_as_arrays(tmp_path, fe_set):
    ms = dataclasses.replace(fe_set, frequencies_hz=list(fe_set.frequencies_hz), M_AE=fe_set.M_AE.tolist())
    back = read_modal_set(write_modal_set(tmp_path, ms))
    assert_arrays_identical(back.frequencies_hz, fe_set.frequencies_hz)
    assert_arrays_identical(back.M_AE, fe_set.M_AE)
    assert back.omega_rad_s.tolist() == (2 * np.pi * fe_set.frequencies_hz).tolist()


@pytest.mark.parametrize("where", ["wrong_name.json", "missing_dir/transmitter.beam.json", "transmitter.beam.txt"])
def test_bad_path_is_refused(tmp_path, fe_set, where):
    with pytest.raises(ModalDataError, match="path"):
        write_modal_set(tmp_path / where, fe_set)


def _negate_first_mode(ms):
    return dataclasses.replace(ms, shapes=dataclasses.replace(ms.shapes, phi_E=ms.shapes.phi_E * np.r_[-1.0, np.ones(ms.n_modes - 1)][:, None, None]))


@pytest.mark.parametrize("change, key", [
    (lambda ms: dataclasses.replace(ms, generalized_mass=ms.generalized_mass * 1.01), "generalized_mass"),
    (lambda ms: dataclasses.replace(ms, M_AE=ms.M_AE * 3.0), "M_AE"),
    (lambda ms: dataclasses.replace(ms, geometry={"length": float("nan")}), "geometry.length"),
    (lambda ms: dataclasses.replace(ms, provenance={"when": object()}), "provenance.when"),
    (lambda ms: dataclasses.replace(ms, source="nastran"), "source"),
    (_negate_first_mode, "phi_E"),
])
def test_writer_refuses_what_the_reader_would_refuse(tmp_path, fe_set, change, key):
    with pytest.raises(ModalDataError, match=key.replace(".", r"\.")) as info:
        write_modal_set(tmp_path, change(fe_set))
    assert info.value.key == key
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("with_old_set", [True, False])
@pytest.mark.parametrize("failing_replace", [1, 2, 3, 4])
def test_crash_mid_write_leaves_no_readable_half_set(tmp_path, monkeypatch, make_fe_set, with_old_set, failing_replace):
    old, new = make_fe_set(seed=0), make_fe_set(seed=1)
    assert old.name == new.name and not np.array_equal(old.frequencies_hz, new.frequencies_hz)
    if with_old_set:
        write_modal_set(tmp_path, old)
    real_replace, calls = os.replace, []

    def crashing_replace(src, dst):
        calls.append(dst)
        if len(calls) == failing_replace:
            raise OSError("simulated crash")
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", crashing_replace)
    with pytest.raises(OSError, match="simulated crash"):
        write_modal_set(tmp_path, new)
    monkeypatch.setattr(os, "replace", real_replace)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # temp files cleaned up
    path = tmp_path / f"{new.name}.json"
    if with_old_set and failing_replace == 1:
        assert_sets_identical(old, read_modal_set(path))  # nothing replaced yet: the old set intact
    else:
        with pytest.raises(ModalDataError) as info:
            read_modal_set(path)
        assert ("checksum mismatch" in str(info.value)) == with_old_set
        assert ("does not exist" in str(info.value)) == (not with_old_set)


def test_thesis_collection_round_trip_and_refusals(tmp_path):
    from modal_data import read_collection, write_collection
    from modal_data.thesis_sets import THESIS_DESCRIPTION, thesis_modal_sets

    sets = thesis_modal_sets()
    path = write_collection(tmp_path / "thesis.json", THESIS_DESCRIPTION, sets)
    back = read_collection(path)
    assert set(back) == {"transmitter", "receiver"}
    assert np.array_equal(back["receiver"].omega_rad_s, sets["receiver"].omega_rad_s)
    member = tmp_path / "receiver.thesis.json"
    member.write_text(member.read_text().replace('"thesis Figure', '"edited thesis Figure'))
    with pytest.raises(ModalDataError, match="checksum"):
        read_collection(path)
    member.unlink()
    with pytest.raises(ModalDataError, match="does not exist"):
        read_collection(path)
