"""NASTRAN external superelement package of the Craig–Bampton model at A (``.asm`` + ``.pch`` +
``.op4``), the hand-off a NASTRAN integrator assembles into a system model; and its reader.

Source documents: MSC Nastran Superelement User's Guide, "External Superelements" (the
``EXTSEOUT`` output a component run makes, ``SEBULK``/``SECONCT`` in the assembly run) and the
Quick Reference Guide entries ``SEBULK``, ``SECONCT``, ``EXTRN``, ``ASET1``, ``QSET1``,
``SPOINT``, ``GRID``. Written by pyyeti's ``nastran.bulk.wtextseout`` (extra ``interop``), the
same layout NASTRAN's own EXTSEOUT gives, with the DOF of :mod:`modal_data.formats.craig_bampton`
(b-set = the interface grid A, components 1–6, then the q-set = one SPOINT per mode):

- ``<name>.extse.asm`` — include in the **assembly** (residual) bulk data: ``SEBULK`` (the
  superelement id :data:`SUPERELEMENT_ID`, ``EXTOP4``, the OP4 read from Fortran unit
  :data:`SUPERELEMENT_ID`), ``SECONCT`` (A and the SPOINTs connected to the residual's DOF of the
  same ids, as explicit pairs: pyNastran 1.4.1 refuses ``THRU`` there), ``GRID`` A in the basic system (= the body frame, m), ``SPOINT``.
- ``<name>.extse.pch`` — include at the **end** of the assembly bulk data: ``BEGIN SUPER``,
  ``EXTRN`` (A ``123456`` and each SPOINT ``0``: the matrices' DOF order), ``GRID`` A,
  ``ASET1 123456 A`` (b-set), ``QSET1 0 <SPOINTs>`` (q-set), ``SPOINT``.
- ``<name>.extse.op4`` — binary OUTPUT4 (pyyeti's native little-endian doubles): ``KAA``,
  ``MAA``, ``BAA`` (viscous modal damping diag(0₆, 2ζω)) in the ``EXTRN`` order, symmetric form 6,
  plus pyyeti's placeholders for the other EXTSEOUT slots (``K4XX``, ``PA``, ``GPXX``, … 1 × 1
  zeros; ``VA`` ones). Executive control of the assembly run:
  ``ASSIGN INPUTT4='<name>.extse.op4' UNIT=101 FORM=UNFORMATTED``.

GRID coordinates carry 8 decimals of the file's length unit (pyyeti's large-field format: 1e-8 m in SI). Both text files
start with ``$ UNITS:`` and ``$ BODY:`` comments (NASTRAN has no unit field;
the reader takes them from there). Renumber A and the SPOINTs at export (``--interface-grid``,
``--spoint-start``) when the assembly already uses grid 1 or SPOINT 1001…. What it cannot carry:
the mode shapes, mode types and the recovery matrices (output transformation: not written).
"""

import re
import tempfile
from pathlib import Path

import numpy as np

from brm_kernel.atomic import staged_files
from modal_data.formats._pyyeti import pyyeti_module
from modal_data.formats.craig_bampton import CraigBampton, N_BOUNDARY, craig_bampton, from_craig_bampton, refuse
from modal_data.formats.units import unit_system

SUPERELEMENT_ID = 101
SUFFIXES = (".asm", ".pch", ".op4")
STEM_SUFFIX = ".extse"
UNITS_COMMENT, BODY_COMMENT = "$ UNITS:", "$ BODY:"


def package_paths(stem) -> dict:
    """{'.asm': path, '.pch': path, '.op4': path} of the package whose files are ``<stem>.*``
    (``stem`` = ``out/<name>.extse``)."""
    stem = Path(stem)
    return {s: stem.with_name(stem.name + s) for s in SUFFIXES}


def write_external_se(stem, cb: CraigBampton) -> list[Path]:
    """Write ``cb`` as the package ``<stem>.asm``, ``.pch``, ``.op4`` (module doc), all three
    replaced together (``brm_kernel.atomic.staged_files``); returns the paths."""
    bulk, n2p = pyyeti_module("nastran.bulk"), pyyeti_module("nastran.n2p")
    grid, spoint1 = int(cb.dof_table[0, 0]), int(cb.dof_table[N_BOUNDARY, 0])
    order = np.r_[np.argsort(cb.dof_table[:N_BOUNDARY, 1]), np.arange(N_BOUNDARY, cb.mass.shape[0])]  # EXTRN: 1-6
    kaa, maa, baa = (a[np.ix_(order, order)] for a in (cb.stiffness, cb.mass, cb.damping))
    uset = n2p.addgrid(None, grid, "b", 0, list(cb.point_a), 0)
    paths = package_paths(stem)
    header = f"{UNITS_COMMENT} {cb.units}\n{BODY_COMMENT} {cb.body}\n"
    with tempfile.TemporaryDirectory(dir=paths[".op4"].parent, prefix=".extse.") as tmp:
        name = str(Path(tmp) / Path(stem).name)
        bulk.wtextseout(name, se=SUPERELEMENT_ID, bset=np.arange(N_BOUNDARY), uset=uset, spoint1=spoint1,
                        kaa=kaa, maa=maa, baa=baa)
        with staged_files(paths[".op4"].parent) as stage:
            for suffix, final in paths.items():
                data = Path(name + suffix).read_bytes()
                if suffix != ".op4":  # pyyeti's title line names the temporary path: name the file instead
                    text = data.decode("ascii").replace(name.upper(), Path(stem).name.upper())
                    data = (header + _explicit_seconct(text)).encode("ascii")
                stage(final.name, data)
    return list(paths.values())


_SECONCT_THRU = re.compile(r"^ {8}\s*(\d+)\s+THRU\s+(\d+)\s+(\d+)\s+THRU\s+(\d+)\s*$", re.M)


def _explicit_seconct(text: str) -> str:
    """``text`` with each ``SECONCT`` continuation ``a THRU b c THRU d`` written as the explicit
    pairs (a c) (a+1 c+1) … (NASTRAN reads both; pyNastran 1.4.1 refuses THRU on SECONCT)."""
    def pairs(m):
        a, b, c, d = (int(g) for g in m.groups())
        if b - a != d - c:
            return m.group(0)
        fields = [f"{v:8d}" for k in range(b - a + 1) for v in (a + k, c + k)]
        return "\n".join(" " * 8 + "".join(fields[i:i + 8]) for i in range(0, len(fields), 8))
    return _SECONCT_THRU.sub(pairs, text)


def write_set(modal_set, out_dir, *, damping_ratio=None, fe_matrices=None, layout=None,
              units: str = "SI") -> list[Path]:
    """The format registry's writer (modal_data.formats.Format.write): ``<name>.extse.asm``,
    ``.pch``, ``.op4`` of the set's Craig–Bampton model with modal damping ζ ``damping_ratio``."""
    return write_external_se(Path(out_dir) / f"{modal_set.name}{STEM_SUFFIX}", craig_bampton(modal_set, damping_ratio, layout, unit_system(units, "--units")))


def extrn_table(path) -> np.ndarray:
    """(N, 2) int rows (id, component) of the ``EXTRN`` entry in the ``.pch`` ``path`` (an
    ``.asm`` names the ``.pch`` of its stem): the DOF order of the superelement's matrices, e.g.
    for an OP4 NASTRAN wrote without our ``DOFTAB`` (``--dof-layout``)."""
    bulk = pyyeti_module("nastran.bulk")
    pch = Path(path).with_suffix(".pch")
    try:
        table = np.asarray(bulk.rdextrn(str(pch)), dtype=np.int64)
    except (OSError, ValueError, IndexError, KeyError, TypeError) as e:
        refuse("extse", "EXTRN", f"not readable ({type(e).__name__}: {e})", pch)
    if table.size == 0:
        refuse("extse", "EXTRN", "missing: the .pch has no EXTRN entry naming the matrices' DOF", pch)
    return table.reshape(-1, 2)


def _comment(lines, prefix: str):
    return next((ln[len(prefix):].strip() for ln in lines if ln.upper().startswith(prefix)), None)


def read_external_se(path, *, body: str | None = None, units=None, point_a=None, normalize: bool = False):
    """A :class:`ModalSet` (source ``extse``) from the package of ``path`` (any of its three
    files; the others beside it with the same stem): the DOF order from the ``.pch``'s
    ``EXTRN`` (pyyeti ``rdextrn``), A's coordinates from its ``GRID`` (or ``point_a``, m),
    ``KAA``/``MAA`` (and ``BAA``) from the ``.op4``, units and body from the comments (or the
    arguments)."""
    bulk, op4 = pyyeti_module("nastran.bulk"), pyyeti_module("nastran.op4")
    path = Path(path)
    paths = package_paths(path.with_suffix(""))
    for suffix in (".pch", ".op4"):
        if not paths[suffix].is_file():
            refuse("extse", suffix[1:], f"missing: an external superelement needs {paths[suffix].name} beside "
                                        f"{path.name}", paths[suffix])
    pch = paths[".pch"]
    lines = pch.read_text(errors="replace").splitlines()
    extrn = extrn_table(pch)
    try:
        found = {k.upper(): v for k, v in op4.read(str(paths[".op4"]), into="dct").items()}
    except (OSError, ValueError, IndexError, KeyError, TypeError, EOFError) as e:
        refuse("extse", "op4", f"not a readable OUTPUT4 file ({type(e).__name__}: {e})", paths[".op4"])
    for key in ("MAA", "KAA"):
        if key not in found:
            refuse("extse", key, f"not in {paths['.op4'].name} (matrices: {sorted(found)})", paths[".op4"])
    point = None
    grids = extrn[extrn[:, 1] != 0, 0]
    if point_a is None and grids.size:  # a point_a given wins over the GRID entry
        xyz = np.asarray(bulk.rdgrids(str(pch)))
        rows = xyz[xyz[:, 0] == grids[0]] if xyz.size else xyz
        point = rows[0, 2:5] if rows.shape[0] else None
    if point is None and point_a is None:
        refuse("extse", "point_a", "missing: no GRID entry for the interface grid and no point_a given (m)", pch)
    body = body or _comment(lines, BODY_COMMENT)
    if not body:
        refuse("extse", "body", "missing: no '$ BODY:' comment and no body given", pch)
    return from_craig_bampton(found["MAA"], found["KAA"], extrn, source="extse", body=body,
                              units=_comment(lines, UNITS_COMMENT) or units, point_a=point_a, file_point=point,
                              damping=found.get("BAA"), normalize=normalize, file=pch,
                              provenance={"file": pch.name})
