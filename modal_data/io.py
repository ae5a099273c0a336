"""Write and read a modal set: ``<dir>/<name>.json`` + ``<name>.npz`` + ``<name>.vtu`` + ``<name>.csv``.

- ``write_modal_set(path, modal_set)``: ``path`` is the JSON path ``<dir>/<name>.json`` (its stem
  must be ``modal_set.name``) or an existing directory (the JSON becomes ``<dir>/<name>.json``).
  The set is checked first with the reader's own checks (``modal_data.validate``): a set the
  reader would refuse is never written. Atomic for all files: each is written to a temporary
  file in the same directory and fsynced, then moved into place with ``os.replace`` in the order
  npz, vtu, csv, json. The JSON names every other file with its SHA-256, so a crash part-way
  leaves either the old set intact or a JSON whose checksums no longer match (the reader
  refuses it); a set is complete when its JSON exists and its checksums match.
- Deterministic bytes: JSON with sorted keys, repr-exact floats (``json`` writes the shortest
  string that reads back to the same float) and no timestamps; the npz is a zip written here
  with a fixed entry date and stored (uncompressed) ``.npy`` entries; so writing the same set
  twice gives byte-identical files and the same checksums. ``content_sha256`` is the checksum of
  the JSON's own content (``modal_data.validate.content_digest``): an edit of any value is refused.
- Arrays are stored as float64 (points, phi_E, phi_R) and int64 (cells).
- The thesis set (no shapes) is the JSON alone, with ``arrays`` and ``exports`` null.
- ``read_modal_set(path)`` refuses with :class:`ModalDataError` (file, key, reason) on the first
  error-level finding of :func:`modal_data.validate.validate`, then builds the ``ModalSet``.
  Free-form dicts (geometry, material, mesh, attachment, checks, provenance) come back as
  parsed JSON: tuples become lists, numpy scalars plain Python numbers.
"""

import io
import json
import zipfile
from pathlib import Path

import numpy as np

from brm_kernel.atomic import staged_files
from brm_kernel.errors import ModalDataError
from modal_data.export import csv_bytes, write_vtu
from modal_data.modal_set import SCHEMA_NAME, SCHEMA_VERSION, Coupling, ModalSet, ModeShapes
from modal_data.validate import (CONVENTIONS, DICT_KEYS, EXPORTS, JSON_FORMAT, UNITS, array_contents,
                                 check_document, content_digest, load, sha256)

ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # the earliest zip date: no timestamp leaks into the bytes


def _jsonable(value, key: str):
    """``value`` as plain JSON data (dict/list/str/int/float/bool/None); refuses anything else."""
    if isinstance(value, dict):
        bad = [k for k in value if not isinstance(k, str)]
        if bad:
            raise ModalDataError(key, f"has non-string key {bad[0]!r}; JSON objects need string keys")
        return {k: _jsonable(v, f"{key}.{k}") for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v, key) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist(), key)
    if isinstance(value, np.generic):
        return _jsonable(value.item(), key)
    if value is None or isinstance(value, (str, bool, int, float)):
        return value
    raise ModalDataError(key, f"holds a {type(value).__name__}, which has no JSON form")


def _float_list(a) -> list:
    """Float64 array as nested lists of Python floats (exact under json repr)."""
    return np.asarray(a, dtype=np.float64).tolist()


def _shape_arrays(shapes: ModeShapes) -> dict:
    return {"cells": np.asarray(shapes.cells, dtype=np.int64), "phi_E": np.asarray(shapes.phi_E, dtype=np.float64),
            "phi_R": np.asarray(shapes.phi_R, dtype=np.float64), "points": np.asarray(shapes.points, dtype=np.float64)}


def npz_bytes(arrays: dict) -> bytes:
    """A deterministic ``.npz``: entries sorted by name, fixed date, stored, no pickle."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as zf:
        for name in sorted(arrays):
            entry = io.BytesIO()
            np.lib.format.write_array(entry, np.ascontiguousarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=ZIP_DATE)
            info.create_system = 3  # fixed, whatever the host
            info.external_attr = 0o644 << 16
            zf.writestr(info, entry.getvalue())
    return buf.getvalue()


def to_document(modal_set: ModalSet) -> tuple[dict, dict | None]:
    """The JSON document (checksums still None) and the npz arrays (None without shapes)."""
    ms = modal_set
    if not isinstance(ms, ModalSet):
        raise ModalDataError("modal_set", f"is a {type(ms).__name__}; expected modal_data.ModalSet")
    emf = {k: _float_list(v) for k, v in ms.effective_mass_fraction.items()}
    doc = {
        "schema": {"name": SCHEMA_NAME, "version": SCHEMA_VERSION},
        "name": ms.name, "body": ms.body, "model": ms.model, "source": ms.source,
        "units": UNITS, "conventions": CONVENTIONS,
        "coupling": {"point": ms.coupling.point, "coordinates": _float_list(ms.coupling.coordinates),
                     "frame": ms.coupling.frame, "columns": list(ms.coupling.columns)},
        "frequencies_hz": _float_list(ms.frequencies_hz),
        "omega_rad_s": _float_list(2.0 * np.pi * np.asarray(ms.frequencies_hz, dtype=np.float64)),
        "generalized_mass": _float_list(ms.generalized_mass),
        "generalized_stiffness": _float_list(ms.generalized_stiffness),
        "M_AE": _float_list(ms.M_AE),
        "M_AR": None if ms.M_AR is None else _float_list(ms.M_AR),
        "mode_types": list(ms.mode_types),
        "effective_mass_fraction": emf,
        "arrays": None, "exports": None, "content_sha256": None,
    }
    doc.update({k: _jsonable(getattr(ms, k), k) for k in DICT_KEYS})
    if ms.shapes is None:
        return doc, None
    arrays = _shape_arrays(ms.shapes)
    doc["arrays"] = {
        "file": f"{ms.name}.npz", "sha256": None, "cell_type": ms.shapes.cell_type,
        "contents": array_contents(arrays),
    }
    doc["exports"] = {k: {"file": f"{ms.name}.{k}", "sha256": None} for k in EXPORTS}
    return doc, arrays


def _json_bytes(doc: dict) -> bytes:
    try:
        text = json.dumps(doc, allow_nan=False, **JSON_FORMAT)
    except ValueError as e:  # NaN/Inf: the checks name the key first; this is the last guard
        raise ModalDataError("<document>", f"not representable as strict JSON ({e})") from None
    return (text + "\n").encode("utf-8")


def _json_path(path, name: str) -> Path:
    path = Path(path)
    if path.is_dir():
        return path / f"{name}.json"
    if path.suffix != ".json" or path.stem != name:
        raise ModalDataError("path", f"{str(path)!r} is not allowed; allowed: an existing directory or "
                                     f"<dir>/{name}.json (the JSON is named after modal_set.name)")
    if not path.parent.is_dir():
        raise ModalDataError("path", f"directory {str(path.parent)!r} does not exist")
    return path


def write_modal_set(path, modal_set: ModalSet) -> Path:
    """Write ``modal_set`` as ``<dir>/<name>.json`` + npz + vtu + csv, atomically (module doc).

    Parameters
    ----------
    path : an existing directory, or ``<existing dir>/<name>.json``.
    modal_set : the set; it is validated first (ModalDataError naming the first error).

    Returns
    -------
    Path of the JSON, which names every other file with its SHA-256."""
    doc, arrays = to_document(modal_set)
    json_file = _json_path(path, modal_set.name)
    directory, name = json_file.parent, modal_set.name
    npz = None
    if arrays is not None:
        npz = npz_bytes(arrays)
        doc["arrays"]["sha256"] = sha256(npz)
    errors = [f for f in check_document(doc, arrays, json_file, directory / f"{name}.npz") if f.severity == "error"]
    if errors:
        raise ModalDataError(errors[0].key, f"refusing to write: {errors[0].reason}", file=errors[0].file)
    stored = _modal_set(doc, arrays)  # the exports show exactly what the files hold
    with staged_files(directory) as stage:  # moved into place in this order: npz, vtu, csv, json last
        if npz is not None:
            stage(f"{name}.npz", npz)
            vtu = stage(f"{name}.vtu", writer=lambda tmp: write_vtu(tmp, stored))
            csv = stage(f"{name}.csv", csv_bytes(stored))
            doc["exports"]["vtu"]["sha256"], doc["exports"]["csv"]["sha256"] = sha256(vtu), sha256(csv)
        doc["content_sha256"] = content_digest(doc)  # last: it covers every value above
        stage(json_file.name, _json_bytes(doc))
    return json_file


def read_modal_set(path) -> ModalSet:
    """Read the set whose JSON is ``path``.

    Parameters
    ----------
    path : ``<dir>/<name>.json`` written by :func:`write_modal_set` (or a thesis member).

    Returns
    -------
    ModalSet, exactly as written (checksums verified). Raises :class:`ModalDataError` on the
    first error finding of ``modal_data.validate.validate``, and only ModalDataError, whatever
    the file holds."""
    try:
        doc, arrays, findings = load(path)
        for f in findings:
            if f.severity == "error":
                raise f.to_error()
        return _modal_set(doc, arrays)
    except ModalDataError:
        raise
    except Exception as e:  # a gap in the checks: still the reader's error
        raise ModalDataError("<document>", f"cannot be read ({type(e).__name__}: {e})", file=path) from None


def _modal_set(doc: dict, arrays: dict | None) -> ModalSet:
    """The ModalSet of a checked document and its arrays."""
    shapes = None
    if arrays is not None:
        shapes = ModeShapes(points=arrays["points"], cells=arrays["cells"], cell_type=doc["arrays"]["cell_type"],
                            phi_E=arrays["phi_E"], phi_R=arrays["phi_R"])
    c = doc["coupling"]
    n = len(doc["frequencies_hz"])
    return ModalSet(
        name=doc["name"], body=doc["body"], model=doc["model"], source=doc["source"],
        frequencies_hz=np.array(doc["frequencies_hz"], dtype=np.float64),
        generalized_mass=np.array(doc["generalized_mass"], dtype=np.float64),
        generalized_stiffness=np.array(doc["generalized_stiffness"], dtype=np.float64),
        M_AE=np.array(doc["M_AE"], dtype=np.float64).reshape(n, len(c["columns"])),
        M_AR=None if doc["M_AR"] is None else np.array(doc["M_AR"], dtype=np.float64),
        mode_types=tuple(doc["mode_types"]),
        coupling=Coupling(point=c["point"], coordinates=tuple(c["coordinates"]), frame=c["frame"],
                          columns=tuple(c["columns"])),
        effective_mass_fraction={k: np.array(v, dtype=np.float64) for k, v in doc["effective_mass_fraction"].items()},
        shapes=shapes,
        **{k: doc[k] for k in DICT_KEYS},
    )

