"""NASTRAN DMIG bulk data of the Craig–Bampton model at A (an includable component); its reader.

Source document: MSC Nastran Quick Reference Guide, bulk data entries ``DMIG``, ``GRID``,
``SPOINT`` (large-field format: 8-character name field, four 16-character data fields, a
``*`` continuation line per further four fields). Each matrix is a header entry ``DMIG NAME 0
IFO=6 (symmetric) TIN=2 TOUT=0`` and one entry per column ``DMIG NAME GJ CJ`` followed by
(G_i, C_i, A_i) per row; for IFO=6 only the upper triangle (row ≤ column) is written, with
every diagonal term (zero ones too, so each DOF is present in every matrix).

Written: a comment block (what, units, how to include), ``GRID`` A (the layout's grid id, default 1,
coordinates in the basic system = the body frame, m), ``SPOINT`` per mode, and the DMIG
matrices ``MAAX`` (mass), ``KAAX`` (stiffness) and ``BAAX`` (viscous modal damping
diag(0₆, 2ζω)). Include it in a NASTRAN deck with, in the bulk data, ``INCLUDE '<file>'``
and, in the case control, ``K2GG = KAAX``, ``M2GG = MAAX``, ``B2GG = BAAX``; connect the
body to the rest of the model at GRID A (renumber A if the id is taken).

Precision: a 16-character field holds 11–13 significant digits (``-1.23456789012D4``; at least
10 for a negative number with a two-digit exponent), so entries carry a relative rounding of
≤ 5e-11, mostly ≤ 5e-13; OP4 and ``.mat`` are bit-exact. Units: SI (kg, m, s), stated in a ``$ UNITS:``
comment (NASTRAN itself has no unit field; :func:`read_dmig` reads that comment or takes
``units``). What it cannot carry: mode shapes, mode types, the body name (``$ BODY:``
comment only).

The reader is pyyeti's (``pyyeti.nastran.bulk.rddmig`` and ``rdgrids``, extra ``interop``).
"""

import re
from pathlib import Path

import numpy as np

from brm_kernel.atomic import replace_file
from modal_data.formats._pyyeti import pyyeti_module
from modal_data.formats.craig_bampton import CraigBampton, craig_bampton, from_craig_bampton, refuse
from modal_data.formats.units import unit_system

MATRIX_NAMES = {"mass": "MAAX", "stiffness": "KAAX", "damping": "BAAX"}
IFO_SYMMETRIC, TIN_REAL_DOUBLE, TOUT_DEFAULT = 6, 2, 0
_FIELD = 16
UNITS_COMMENT = "$ UNITS:"
BODY_COMMENT = "$ BODY:"


def _real(v: float) -> str:
    """``v`` in a 16-character double-precision field (``-1.23456789012D4``: D exponent with
    no sign or leading zeros to spare, as NASTRAN reads it) with as many digits as fit."""
    for digits in range(15, -1, -1):
        mantissa, exponent = f"{v:.{digits}e}".split("e")
        text = f"{mantissa}D{int(exponent)}"
        if len(text) <= _FIELD:
            return f"{text:>{_FIELD}}"
    raise ValueError(f"{v!r} does not fit a 16-character field")


def _card(name: str, fields: list) -> str:
    """A large-field entry: ``name*`` then the fields four per line (16 characters each)."""
    cells = [f"{str(f):>{_FIELD}}" if not isinstance(f, float) else _real(f) for f in fields]
    lines = []
    for i in range(0, max(len(cells), 1), 4):
        head = f"{name + '*':<8s}" if i == 0 else f"{'*':<8s}"
        lines.append((head + "".join(cells[i:i + 4])).rstrip())
    return "\n".join(lines) + "\n"


def _dmig(name: str, a: np.ndarray, table: np.ndarray) -> str:
    out = [_card("DMIG", [name, 0, IFO_SYMMETRIC, TIN_REAL_DOUBLE, TOUT_DEFAULT, "", "", ""])]
    for j in range(a.shape[1]):
        fields = [name, int(table[j, 0]), int(table[j, 1]), ""]
        for i in range(j + 1):
            if a[i, j] != 0.0 or i == j:
                fields += [int(table[i, 0]), int(table[i, 1]), float(a[i, j]), ""]
        out.append(_card("DMIG", fields))
    return "".join(out)


def dmig_text(cb: CraigBampton) -> str:
    """The bulk-data text described in the module docstring."""
    n = cb.n_modes
    grid, spoints = int(cb.dof_table[0, 0]), cb.dof_table[6:, 0]
    head = [
        f"$ brm Craig-Bampton model of {cb.name} at its attachment point A (modal_data.formats.dmig)",
        f"{UNITS_COMMENT} {cb.units}",
        f"{BODY_COMMENT} {cb.body}",
        f"$ DOF: GRID {grid} components 1-6 (tx ty tz rx ry rz, body frame), then SPOINT "
        f"{int(spoints[0])}-{int(spoints[-1])} = modes 1-{n} (unit modal mass)",
        f"$ modal damping ratio per mode: {' '.join(f'{z:g}' for z in cb.damping_ratio)}",
        "$ case control: K2GG = KAAX, M2GG = MAAX, B2GG = BAAX",
    ]
    x, y, z = cb.point_a
    body = [_card("GRID", [grid, "", float(x), float(y), float(z), "", "", ""])]
    body += ["SPOINT  " + "".join(f"{int(s):8d}" for s in spoints[i:i + 8]) + "\n" for i in range(0, n, 8)]  # small field
    for key, name in MATRIX_NAMES.items():
        body.append(_dmig(name, getattr(cb, key), cb.dof_table))
    return "\n".join(head) + "\n" + "".join(body)


def write_dmig(path, cb: CraigBampton) -> Path:
    """Write :func:`dmig_text` of ``cb`` to ``path`` (replaced whole); returns the path."""
    return replace_file(path, dmig_text(cb).encode("ascii"))


def write_set(modal_set, out_dir, *, damping_ratio=None, fe_matrices=None, layout=None,
              units: str = "SI") -> list[Path]:
    """The format registry's writer (modal_data.formats.Format.write): ``<name>.dmig`` of the
    set's Craig–Bampton model with modal damping ζ ``damping_ratio``."""
    return [write_dmig(Path(out_dir) / f"{modal_set.name}.dmig", craig_bampton(modal_set, damping_ratio, layout, unit_system(units, "--units")))]


_DMIG_NAME = re.compile(r"^DMIG\*?\s*[,\s]\s*([A-Za-z][A-Za-z0-9]*)", re.IGNORECASE)


def dmig_names(lines) -> set[str]:
    """The (upper-case) names of the DMIG entries in bulk-data ``lines`` (small, large or free
    field: ``DMIG``/``DMIG*`` then the name)."""
    return {m.group(1).upper() for ln in lines if (m := _DMIG_NAME.match(ln))}


def _comment(lines, prefix: str):
    return next((ln[len(prefix):].strip() for ln in lines if ln.upper().startswith(prefix)), None)


def read_dmig(path, *, body: str | None = None, units=None, point_a=None, normalize: bool = False,
              names: dict = MATRIX_NAMES):
    """A :class:`ModalSet` (source ``dmig``) from DMIG bulk data holding ``names['mass']`` and
    ``names['stiffness']`` (optionally ``names['damping']``): the DOF table is the DMIG's own
    (grid, component) index; A's coordinates from its ``GRID`` entry or ``point_a``; units from
    the ``$ UNITS:`` comment or ``units``; the body from ``$ BODY:`` or ``body``."""
    bulk = pyyeti_module("nastran.bulk")
    try:
        lines = Path(path).read_text(errors="replace").splitlines()
    except OSError as e:
        refuse("dmig", "file", f"not readable ({e})", path)
    present = dmig_names(lines)
    needed = f"DMIG {names['mass']} (mass) and {names['stiffness']} (stiffness) over GRID A 1-6 and one SPOINT per mode"
    if not present:
        refuse("dmig", "file", f"has no DMIG entries; a Craig-Bampton model needs {needed}", path)
    for role in ("mass", "stiffness"):
        if names[role] not in present:
            refuse("dmig", names[role], f"no DMIG {names[role]} in the file (found: {', '.join(sorted(present))}); "
                                        f"needs {needed}", path)
    try:  # pyyeti's own failures on malformed entries include a TypeError
        found = bulk.rddmig(str(path), [n for n in names.values() if n in present], square=True)
    except (OSError, ValueError, IndexError, KeyError, TypeError) as e:
        refuse("dmig", "file", f"not readable as NASTRAN bulk data with DMIG entries ({type(e).__name__}: {e})", path)
    found = {k.upper(): v for k, v in found.items()}
    mass = found[names["mass"]]
    index = mass.index
    table = np.array([(int(g), int(c)) for g, c in index])
    if not index.equals(mass.columns):
        refuse("dmig", names["mass"], "row and column DOF differ; expected a square matrix over one DOF set", path)
    mats = {}
    for role, name in names.items():
        if name in found:
            mats[role] = found[name].reindex(index=index, columns=index, fill_value=0.0).to_numpy(float)
    units = _comment(lines, UNITS_COMMENT) or units
    body = body or _comment(lines, BODY_COMMENT)
    if not body:
        refuse("dmig", "body", "missing: no '$ BODY:' comment and no body given", path)
    grids = table[table[:, 1] != 0, 0]
    point = None
    if point_a is None and grids.size:  # a point_a given wins over the GRID entry
        try:
            xyz = np.asarray(bulk.rdgrids(str(path)))
        except (OSError, ValueError, IndexError, KeyError):
            xyz = np.zeros((0, 6))
        rows = xyz[xyz[:, 0] == grids[0]] if xyz.size else xyz
        if rows.shape[0]:
            point = rows[0, 2:5]
    if point is None and point_a is None:
        refuse("dmig", "point_a", "missing: no GRID entry for the interface grid and no point_a given (m)", path)
    return from_craig_bampton(mats["mass"], mats["stiffness"], table, source="dmig", body=body, units=units,
                              point_a=point_a, file_point=point, damping=mats.get("damping"), normalize=normalize, file=path,
                              provenance={"file": Path(path).name})
