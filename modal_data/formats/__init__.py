"""Exchange formats of a modal set: one module per format, each stating its source document,
units, DOF conventions and what it cannot carry (``craig_bampton``: the Craig–Bampton model at A
that op4, dmig and mat write and read; ``calculix``: the cross-check deck, not an exchange format).

The formats are records (:class:`Format`: name, suffixes, writer, reader or None, whether it
needs the FE model, one line of help) in the registry :data:`FORMATS`, in registration order;
:func:`export`, :func:`read_set`, :func:`parse_formats` and the ``--format`` / ``--export`` help
of ``python -m brm export`` and ``python -m brm run`` all read it. A new format is a module
with a writer (and reader) of the signatures below plus one :func:`register_format` call here.
:func:`export` writes one format of a set into a directory; :func:`read_set` reads a set from
any file ``brm`` understands (our JSON, a collection member, or an imported format's file).
"""

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from brm_kernel.errors import ModalDataError
from brm_kernel.safe_read import MAX_JSON_BYTES, SafeReadError, parse_json
from modal_data.collection import COLLECTION_SCHEMA, read_collection
from modal_data.formats import dmig, exudyn, matlab, mbdyn, nastran_se, op4, uff, vtu
from modal_data.formats.craig_bampton import DofLayout
from modal_data.formats.units import UNIT_SYSTEMS, unit_system
from modal_data.io import read_modal_set

# an imported Craig–Bampton file: its MAX_DOF-row model in ASCII stays far below; refused by
# its size before any byte is read
MAX_IMPORT_BYTES = 2**30


@dataclass(frozen=True)
class Format:
    """One exchange format of a modal set.

    name : what ``--format`` / ``--export`` and :func:`export` take (no comma, not ``all``).
    suffixes : the lower-case endings of its files; :func:`read_set` picks ``read`` by them.
    write : ``write(modal_set, out_dir, *, damping_ratio=None, fe_matrices=None) -> [Path]``
        writes the set's files, ``<set name><suffix>``, into the existing directory ``out_dir``;
        ``damping_ratio`` ζ per mode (None = 0), ``fe_matrices`` as ``fem.modal_export.fe_matrices``.
    read : ``read(path, *, body, units=None, point_a=None) -> ModalSet``, or None (written only).
    needs_fe_model : ``write`` needs ``fe_matrices`` (K and M, which a modal set does not hold):
        only the main job's ``--export`` can write it.
    description : one line for the commands' help.
    dofs_per_node : the DOF per node of the sets it can write (the main job skips other sets).
    options : the further keywords ``write`` / ``read`` take: ``layout`` (the NASTRAN DOF
        numbering written, :class:`~modal_data.formats.craig_bampton.DofLayout`), ``units`` (the
        unit system written, a name of :data:`~modal_data.formats.units.UNIT_SYSTEMS`), ``dof_layout``
        (the DOF table of a file that has none); :func:`export` / :func:`read_set` pass them only
        to the formats that name them."""

    name: str
    suffixes: tuple
    write: Callable
    read: Callable | None
    needs_fe_model: bool
    description: str
    dofs_per_node: tuple = (3, 6)
    options: tuple = ()


FORMATS: dict[str, Format] = {}


def register_format(fmt: Format) -> Format:
    """Add ``fmt`` to :data:`FORMATS` (after those before it: the order of ``all`` and of the help).
    Raises ValueError for a taken or unusable name, or a reader suffix another reader has."""
    if not fmt.name or "," in fmt.name or fmt.name == "all" or fmt.name in FORMATS:
        raise ValueError(f"format name {fmt.name!r} is taken or unusable (empty, 'all', or with a comma)")
    taken = set(import_suffixes()) & set(fmt.suffixes) if fmt.read is not None else set()
    if taken:
        raise ValueError(f"format {fmt.name!r}: suffix {sorted(taken)[0]!r} is read by {import_suffixes()[sorted(taken)[0]]!r}")
    FORMATS[fmt.name] = fmt
    return fmt


def unregister_format(name: str) -> None:
    """Remove the format ``name`` from :data:`FORMATS` (a test's cleanup)."""
    del FORMATS[name]


def format_names(*, needs_fe_model: bool | None = None) -> tuple:
    """The registered formats' names in order; ``needs_fe_model=False``: those a set alone gives."""
    return tuple(n for n, f in FORMATS.items() if needs_fe_model is None or f.needs_fe_model == needs_fe_model)


def import_suffixes() -> dict:
    """{suffix: format name} of the formats :func:`read_set` reads."""
    return {s: f.name for f in FORMATS.values() if f.read is not None for s in f.suffixes}


def formats_help(names) -> str:
    """The help lines of the formats ``names``: name, the endings of its files, its description."""
    width = max(len(n) for n in names)
    return "\n".join(f"  {n:<{width}}  {FORMATS[n].description} ({', '.join(FORMATS[n].suffixes)})" for n in names)


for _fmt in (
    Format("op4", (".op4",), op4.write_set, op4.read_op4, False,
           "NASTRAN OUTPUT4 of the Craig–Bampton model at A, ASCII and binary",
           options=("layout", "units", "dof_layout")),
    Format("dmig", (".dmig", ".bdf", ".pch"), dmig.write_set, dmig.read_dmig, False,
           "NASTRAN DMIG bulk data of the Craig–Bampton model at A", options=("layout", "units")),
    Format("mat", (".mat",), matlab.write_set, matlab.read_mat, False,
           "MATLAB / Simulink .mat of the Craig–Bampton model at A",
           options=("layout", "units", "dof_layout")),
    Format("extse", (".asm",), nastran_se.write_set, nastran_se.read_external_se, False,
           "NASTRAN external superelement .asm + .pch + .op4 of the Craig–Bampton model at A (pyyeti)",
           options=("layout", "units")),
    Format("mbdyn", (".fem",), mbdyn.write_set, None, False, "MBDyn modal element data"),
    Format("uff", (".uff",), uff.write_set, None, False, "Universal File datasets 164, 2411, 2412, 55: the mode shapes"),
    Format("vtu", (".pvd", ".vtu"), vtu.write_set, None, False,
           "ParaView series: one .pvd and one VTU per mode"),
    Format("exudyn", (".exudyn.npz",), exudyn.write_set, None, True,
           "the FE model's sparse K, M, nodes and interface nodes for Exudyn's FEMinterface",
           (exudyn.DOFS_PER_NODE,)),
):
    register_format(_fmt)


def parse_formats(text: str | None, option: str = "--format", allowed: tuple | None = None) -> tuple:
    """The formats named in ``text`` (comma-separated, ``all``, or empty = none), in ``allowed``
    order (default: every registered format); a name not in ``allowed`` raises
    :class:`ModalDataError` naming ``option``."""
    allowed = format_names() if allowed is None else allowed
    names = [t.strip() for t in (text or "").split(",") if t.strip()]
    if names == ["all"]:
        return allowed
    bad = [t for t in names if t not in allowed]
    if bad:
        raise ModalDataError(option, f"{bad[0]!r} is not allowed; allowed: a comma-separated subset of "
                                     f"{', '.join(allowed)}, or all")
    return tuple(f for f in allowed if f in names)


def export(modal_set, fmt: str, out_dir, *, damping_ratio=None, fe_matrices: dict | None = None,
           layout=None, units: str = "SI") -> list[Path]:
    """Write ``modal_set`` in format ``fmt`` (a name in :data:`FORMATS`) into the existing
    directory ``out_dir`` as ``<name>.<suffix>``; ``damping_ratio`` ζ per mode for the
    Craig–Bampton formats and UFF (default 0); ``fe_matrices`` the FE model's K, M, points,
    interface_nodes, point_a, dofs_per_node (``fem.modal_export.fe_matrices``) for a format that
    needs the FE model (``exudyn``); ``layout`` the NASTRAN DOF numbering of the formats that take
    it (:class:`~modal_data.formats.craig_bampton.DofLayout`; default GRID 1, SPOINT 1001…);
    ``units`` the unit system of those formats (SI, mm-t-s, in-lbf-s; MBDyn, UFF, VTU and Exudyn
    files stay SI; another name is refused before anything is written). Returns the paths written."""
    unit_system(units, "--units")
    if fmt not in FORMATS:
        raise ModalDataError("format", f"{fmt!r} is not allowed; allowed: {', '.join(FORMATS)}")
    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise ModalDataError("out", f"{str(out_dir)!r} is not an existing directory")
    if FORMATS[fmt].needs_fe_model and fe_matrices is None:
        raise ModalDataError("format", f"{fmt} needs the FE model's K and M, which a modal set does not hold; "
                                       f"pipeline.py --export {fmt} writes it")
    extra = {k: v for k, v in (("layout", layout), ("units", units))
             if k in FORMATS[fmt].options and v is not None}
    return FORMATS[fmt].write(modal_set, out_dir, damping_ratio=damping_ratio, fe_matrices=fe_matrices, **extra)


def read_set(path, *, body: str, units=None, point_a=None, dof_layout=None):
    """The modal set of ``body`` in ``path``: a modal-set JSON, a collection JSON (its member
    labelled ``body``), or a file of a format with a reader (OP4 / DMIG / ``.mat`` Craig–Bampton
    files; suffixes :func:`import_suffixes`; ``units`` and ``point_a`` for what the file does not state;
    ``dof_layout`` — a DofLayout or an (N, 2) table — for an OP4 or ``.mat`` without a DOF table,
    e.g. one NASTRAN wrote; DMIG and external superelements name their own DOF)."""
    path = Path(path)
    if not path.is_file():
        raise ModalDataError("path", "does not exist", file=path)
    suffixes = import_suffixes()
    fmt = next((suffixes[s] for s in sorted(suffixes, key=len, reverse=True) if path.name.lower().endswith(s)), None)
    limit = MAX_IMPORT_BYTES if fmt is not None else MAX_JSON_BYTES
    if path.stat().st_size > limit:
        raise ModalDataError("path", f"is {path.stat().st_size} bytes; at most {limit} allowed (refused before "
                                     "reading)", file=path)
    fmt = external_superelement_refinement(path, fmt)
    if fmt is not None:
        extra = {"dof_layout": dof_layout} if dof_layout is not None and "dof_layout" in FORMATS[fmt].options else {}
        return FORMATS[fmt].read(path, body=body, units=units, point_a=point_a, **extra)
    if path.suffix.lower() != ".json":
        raise ModalDataError("path", f"suffix {path.suffix!r} is not allowed; allowed: .json, "
                                     f"{', '.join(sorted(suffixes))}", file=path)
    members = read_json_sets(path)
    if len(members) == 1:
        return next(iter(members.values()))
    if body not in members:
        raise ModalDataError("sets", f"has no member {body!r}; members: {sorted(members)}", file=path)
    return members[body]


def external_superelement_refinement(path: Path, fmt: str | None) -> str | None:
    """``fmt`` (the reader picked by suffix), except that a ``.pch`` with an ``EXTRN`` entry and no
    ``DMIG``, and an ``.op4`` with such a ``.pch`` of its stem beside it, are an external
    superelement's (``extse``: the DOF order then comes from that ``EXTRN``)."""
    pch = path.with_suffix(".pch")
    if fmt in ("dmig", "op4") and pch.is_file():
        lines = pch.read_text(errors="replace").splitlines()
        if any(ln.upper().startswith("EXTRN") for ln in lines) and not dmig.dmig_names(lines):
            return "extse"
    return fmt


def add_layout_options(p, *, reading: bool) -> None:
    """The NASTRAN DOF-numbering options of a command (dest interface_grid, spoint_start,
    interface_components and, when ``reading``, dof_layout): for an export they renumber A and
    the SPOINTs; for an import they give the DOF table of an OP4/``.mat`` that has none."""
    what = "of an OP4/.mat without DOFTAB (rows in NASTRAN's id order)" if reading else "written (renumbered)"
    p.add_argument("--interface-grid", type=int, dest="interface_grid", metavar="N",
                   help=f"grid id of the interface A {what} (default 1)")
    p.add_argument("--spoint-start", type=int, dest="spoint_start", metavar="M",
                   help=f"SPOINT id of mode 1 {what}; mode k is M + k - 1 (default 1001)")
    p.add_argument("--interface-components", dest="interface_components", metavar="ORDER",
                   help=f"order of A's components 1-6 in the matrices {what} (default 123456)")
    if reading:
        p.add_argument("--dof-layout", dest="dof_layout", metavar="FILE.pch",
                       help="a NASTRAN .pch (or its .asm) whose EXTRN entry gives the DOF order of an OP4 without DOFTAB")


def layout_from_options(args):
    """The :class:`~modal_data.formats.craig_bampton.DofLayout` (or, with ``--dof-layout``, the
    EXTRN table) the options of :func:`add_layout_options` give; None when none is given."""
    given = {k: getattr(args, k, None) for k in ("interface_grid", "spoint_start", "interface_components")}
    if getattr(args, "dof_layout", None):
        if any(v is not None for v in given.values()):
            raise ModalDataError("--dof-layout", "is given with --interface-grid/--spoint-start/--interface-components; "
                                                 "use one or the other")
        if not Path(args.dof_layout).with_suffix(".pch").is_file():
            raise ModalDataError("--dof-layout", "does not exist (a .pch, or an .asm with its .pch beside it)",
                                 file=Path(args.dof_layout).with_suffix(".pch"))
        return nastran_se.extrn_table(args.dof_layout)
    if all(v is None for v in given.values()):
        return None
    default = DofLayout()
    return DofLayout(interface_grid=default.interface_grid if given["interface_grid"] is None else given["interface_grid"],
                     spoint_start=default.spoint_start if given["spoint_start"] is None else given["spoint_start"],
                     components=given["interface_components"] or default.components)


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
