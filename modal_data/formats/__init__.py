"""Exchange formats of a modal set: one module per format, each stating its source document,
units, DOF conventions and what it cannot carry.

- ``craig_bampton``: the Craig–Bampton model at A (mass, stiffness, damping, DOF table) and
  the import of such a pair into a :class:`~modal_data.ModalSet`;
- ``op4`` (NASTRAN OUTPUT4, ASCII and binary), ``dmig`` (NASTRAN DMIG bulk data), ``matlab``
  (``.mat``): that model written, and read back (OP4/DMIG through pyyeti, extra ``interop``);
- ``mbdyn``: the MBDyn modal element ``.fem`` (record groups 1–10 and 12, synthetic node A);
- ``uff``: Universal File datasets 164, 2411, 2412, 55 (mode shapes for test correlation);
- ``vtu``: a ParaView series (``.pvd`` + one VTU per mode, stable field names);
- ``exudyn``: the solid's sparse K, M, nodes and interface node set for Exudyn's FEMinterface;
- ``calculix``: the C3D20 cross-check deck and the ``.dat`` reader.

:func:`export` writes one format of a set into a directory; :func:`read_set` reads a set from
any file ``brm`` understands (our JSON, a collection member, or an imported Craig–Bampton file).
"""

from pathlib import Path

from modal_data.collection import COLLECTION_SCHEMA, read_collection
from brm_kernel.errors import ModalDataError
from modal_data.formats.craig_bampton import craig_bampton
from modal_data.formats.dmig import read_dmig, write_dmig
from modal_data.formats.matlab import read_mat, write_mat
from modal_data.formats.exudyn import write_fe_matrices
from modal_data.formats.mbdyn import write_mbdyn
from modal_data.formats.op4 import read_op4, write_op4
from modal_data.formats.uff import write_uff
from modal_data.formats.vtu import write_mode_series
from modal_data.io import read_modal_set
from brm_kernel.safe_read import SafeReadError, parse_json

CRAIG_BAMPTON_FORMATS = ("op4", "dmig", "mat")
SET_FORMATS = (*CRAIG_BAMPTON_FORMATS, "mbdyn", "uff", "vtu")  # written from a modal set alone
EXPORT_FORMATS = (*SET_FORMATS, "exudyn")  # exudyn also needs the FE model's K and M
IMPORT_SUFFIXES = {".op4": "op4", ".dmig": "dmig", ".bdf": "dmig", ".pch": "dmig", ".mat": "mat"}


def parse_formats(text: str | None, option: str = "--format", allowed: tuple = EXPORT_FORMATS) -> tuple:
    """The formats named in ``text`` (comma-separated, ``all``, or empty = none), in ``allowed``
    order; a name not in ``allowed`` raises :class:`ModalDataError` naming ``option``."""
    names = [t.strip() for t in (text or "").split(",") if t.strip()]
    if names == ["all"]:
        return allowed
    bad = [t for t in names if t not in allowed]
    if bad:
        raise ModalDataError(option, f"{bad[0]!r} is not allowed; allowed: a comma-separated subset of "
                                     f"{', '.join(allowed)}, or all")
    return tuple(f for f in allowed if f in names)


def export(modal_set, fmt: str, out_dir, *, damping_ratio=None, fe_matrices: dict | None = None) -> list[Path]:
    """Write ``modal_set`` in format ``fmt`` (one of :data:`EXPORT_FORMATS`) into the existing
    directory ``out_dir`` as ``<name>.<suffix>``; ``damping_ratio`` ζ per mode for the
    Craig–Bampton formats and UFF (default 0); ``fe_matrices`` the FE model's K, M, points,
    interface_nodes, point_a, dofs_per_node (``fem.modal_export.fe_matrices``) for ``exudyn``.
    Returns the paths written."""
    if fmt not in EXPORT_FORMATS:
        raise ModalDataError("format", f"{fmt!r} is not allowed; allowed: {', '.join(EXPORT_FORMATS)}")
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise ModalDataError("out", f"{str(out_dir)!r} is not an existing directory")
    if fmt == "vtu":
        return write_mode_series(out_dir, modal_set)
    if fmt == "exudyn":
        if fe_matrices is None:
            raise ModalDataError("format", "exudyn needs the FE model's K and M, which a modal set does not hold; "
                                           "pipeline.py --export exudyn writes it")
        return [write_fe_matrices(out_dir / f"{modal_set.name}.exudyn.npz", name=modal_set.name, **fe_matrices)]
    if fmt == "mbdyn":
        return [write_mbdyn(out_dir / f"{modal_set.name}.fem", modal_set)]
    if fmt == "uff":
        return [write_uff(out_dir / f"{modal_set.name}.uff", modal_set, damping_ratio)]
    stem = out_dir / modal_set.name
    cb = craig_bampton(modal_set, damping_ratio)
    if fmt == "op4":
        return [write_op4(stem.with_name(f"{stem.name}.op4"), cb),
                write_op4(stem.with_name(f"{stem.name}.binary.op4"), cb, binary=True)]
    if fmt == "dmig":
        return [write_dmig(stem.with_name(f"{stem.name}.dmig"), cb)]
    return [write_mat(stem.with_name(f"{stem.name}.mat"), cb)]


def read_set(path, *, body: str, units=None, point_a=None):
    """The modal set of ``body`` in ``path``: a modal-set JSON, a collection JSON (its member
    labelled ``body``), or an OP4 / DMIG / ``.mat`` Craig–Bampton file (suffixes
    :data:`IMPORT_SUFFIXES`; ``units`` and ``point_a`` for what the file does not state)."""
    path = Path(path)
    if not path.is_file():
        raise ModalDataError("path", "does not exist", file=path)
    fmt = IMPORT_SUFFIXES.get(path.suffix.lower())
    if fmt == "op4":
        return read_op4(path, body=body, units=units, point_a=point_a)
    if fmt == "dmig":
        return read_dmig(path, body=body, units=units, point_a=point_a)
    if fmt == "mat":
        return read_mat(path, body=body, units=units, point_a=point_a)
    if path.suffix.lower() != ".json":
        raise ModalDataError("path", f"suffix {path.suffix!r} is not allowed; allowed: .json, "
                                     f"{', '.join(sorted(IMPORT_SUFFIXES))}", file=path)
    members = read_json_sets(path)
    if len(members) == 1:
        return next(iter(members.values()))
    if body not in members:
        raise ModalDataError("sets", f"has no member {body!r}; members: {sorted(members)}", file=path)
    return members[body]


def read_json_sets(path) -> dict:
    """{label: ModalSet} of a collection JSON, or {name: set} of a modal-set JSON."""
    path = Path(path)
    try:
        schema = parse_json(path.read_bytes()).get("schema")
    except (SafeReadError, AttributeError):
        schema = None  # the set reader names what is wrong
    if schema == COLLECTION_SCHEMA:
        return read_collection(path)
    s = read_modal_set(path)
    return {s.name: s}
