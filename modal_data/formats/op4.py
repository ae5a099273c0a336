"""NASTRAN OUTPUT4 (``.op4``) of the Craig–Bampton model at A, ASCII or binary; and its reader.

Source document: MSC Nastran DMAP Programmer's Guide, OUTPUT4 module (the "non-sparse"
format): per matrix a header (columns, rows, form, type, 8-character name; ASCII adds the
Fortran format ``1P,3E23.16``), one record per column with a non-zero entry (column, first
row, word count, the values from the first to the last non-zero row), and a closing record
for column ncol + 1. Form 6 = symmetric, 2 = rectangular; type 2 = real double precision.
ASCII carries 17 significant digits (bit-exact doubles); binary is Fortran unformatted,
little-endian, 4-byte record markers, 8-byte reals.

Matrices written (DOF order of :mod:`modal_data.formats.craig_bampton`: A components 1–6, then
one scalar point per mode): ``MAA`` (mass), ``KAA`` (stiffness), ``BAA`` (viscous modal
damping, diag(0₆, 2ζω)), and two the OUTPUT4 format has no slot for, so they are matrices too:
``DOFTAB`` ((6 + n) × 2: id, component — the USET-like DOF table) and ``POINTA`` (3 × 1: A in
the body frame, m).

What it cannot carry: units (OP4 has no text: :func:`read_op4` needs ``units``), names of
the body or of the modes, mode shapes.

The reader is pyyeti's (``pyyeti.nastran.op4``, extra ``interop``): it also reads the sparse
and bigmat forms NASTRAN writes, which this writer never produces.
"""

import struct
from pathlib import Path

import numpy as np

from brm_kernel.atomic import replace_file
from modal_data.formats._pyyeti import pyyeti_module
from modal_data.formats.craig_bampton import CraigBampton, craig_bampton, file_dof_table, from_craig_bampton, refuse
from modal_data.formats.units import unit_system

FORM_SYMMETRIC, FORM_RECTANGULAR, TYPE_REAL_DOUBLE = 6, 2, 2
_ASCII_NUMBER = "{:23.16E}"
_PER_LINE = 3
_END_VALUE = 2.0**0.5  # the closing record's one value, as NASTRAN and pyyeti write it


def _matrices(cb: CraigBampton) -> dict:
    return {"MAA": cb.mass, "KAA": cb.stiffness, "BAA": cb.damping,
            "DOFTAB": cb.dof_table.astype(np.float64), "POINTA": np.asarray(cb.point_a, float).reshape(3, 1)}


def _columns(a: np.ndarray):
    """(column, first row, values) of every column with a non-zero entry (0-based)."""
    for c in range(a.shape[1]):
        nz = np.flatnonzero(a[:, c])
        if nz.size:
            yield c, int(nz[0]), a[nz[0]:nz[-1] + 1, c]


def _form(a: np.ndarray) -> int:
    return FORM_SYMMETRIC if a.shape[0] == a.shape[1] and np.array_equal(a, a.T) else FORM_RECTANGULAR


def ascii_op4(matrices: dict) -> bytes:
    """The ASCII OUTPUT4 text of ``matrices`` ({name: 2-D float array}, in order)."""
    out = []
    for name, a in matrices.items():
        rows, cols = a.shape
        out.append(f"{cols:8d}{rows:8d}{_form(a):8d}{TYPE_REAL_DOUBLE:8d}{name:<8s}1P,3E23.16\n")
        for c, first, values in _columns(a):
            out.append(f"{c + 1:8d}{first + 1:8d}{values.size:8d}\n")
            for i in range(0, values.size, _PER_LINE):
                out.append("".join(_ASCII_NUMBER.format(v) for v in values[i:i + _PER_LINE]) + "\n")
        out.append(f"{cols + 1:8d}{1:8d}{1:8d}\n{_ASCII_NUMBER.format(_END_VALUE)}\n")
    return "".join(out).encode("ascii")


def _record(payload: bytes) -> bytes:
    marker = struct.pack("<i", len(payload))
    return marker + payload + marker


def binary_op4(matrices: dict) -> bytes:
    """The binary (little-endian, double precision) OUTPUT4 bytes of ``matrices``."""
    out = []
    for name, a in matrices.items():
        rows, cols = a.shape
        out.append(_record(struct.pack("<4i8s", cols, rows, _form(a), TYPE_REAL_DOUBLE, f"{name:<8s}".encode())))
        for c, first, values in _columns(a):
            out.append(_record(struct.pack("<3i", c + 1, first + 1, 2 * values.size)
                               + np.asarray(values, "<f8").tobytes()))
        out.append(_record(struct.pack("<3id", cols + 1, 1, 2, _END_VALUE)))
    return b"".join(out)


def write_op4(path, cb: CraigBampton, binary: bool = False) -> Path:
    """Write ``cb`` as MAA, KAA, BAA, DOFTAB, POINTA to ``path`` (ASCII, or binary when
    ``binary``), replacing the file whole; returns the path."""
    return replace_file(path, (binary_op4 if binary else ascii_op4)(_matrices(cb)))


def write_set(modal_set, out_dir, *, damping_ratio=None, fe_matrices=None, layout=None,
              units: str = "SI") -> list[Path]:
    """The format registry's writer (modal_data.formats.Format.write): ``<name>.op4`` (ASCII) and
    ``<name>.binary.op4`` of the set's Craig–Bampton model with modal damping ζ ``damping_ratio``."""
    cb = craig_bampton(modal_set, damping_ratio, layout, unit_system(units, "--units"))
    return [write_op4(Path(out_dir) / f"{modal_set.name}.op4", cb),
            write_op4(Path(out_dir) / f"{modal_set.name}.binary.op4", cb, binary=True)]


def read_op4(path, *, body: str, units=None, point_a=None, dof_layout=None, normalize: bool = False):
    """A :class:`ModalSet` (source ``op4``) from an OP4 holding ``MAA`` and ``KAA`` (and
    optionally ``BAA``) in SI; the DOF table is ``DOFTAB``, or for a file without one (an OP4
    NASTRAN wrote) the one ``dof_layout`` gives (a :class:`DofLayout` or an (N, 2) id, component
    table: :func:`~modal_data.formats.craig_bampton.file_dof_table`); A's coordinates ``POINTA``
    or ``point_a`` (m). ``units`` must be given (OP4 states none). Refusals as
    :func:`modal_data.formats.craig_bampton.from_craig_bampton`."""
    op4 = pyyeti_module("nastran.op4")
    try:
        found = {k.upper(): v for k, v in op4.read(str(path), into="dct").items()}
    except (OSError, ValueError, RuntimeError, struct.error, EOFError, IndexError, KeyError) as e:
        refuse("op4", "file", f"not a readable OUTPUT4 file ({e})", path)  # RuntimeError: pyyeti's empty file
    for key in ("MAA", "KAA"):
        if key not in found:
            refuse("op4", key, f"not in the file (matrices found: {sorted(found)}); expected MAA and KAA", path)
    table = file_dof_table("op4", found.get("DOFTAB"), dof_layout, found["MAA"].shape[0], path)
    if "POINTA" not in found and point_a is None:
        refuse("op4", "point_a", "missing: no POINTA matrix in the file and no point_a given (A's coordinates, m)", path)
    return from_craig_bampton(found["MAA"], found["KAA"], table, source="op4", body=body,
                              units=units, point_a=point_a, file_point=found["POINTA"].ravel() if "POINTA" in found else None,
                              damping=found.get("BAA"), normalize=normalize, file=path,
                              provenance={"file": Path(path).name})
