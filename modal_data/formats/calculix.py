"""CalculiX (Abaqus-format) cross-check deck for a solid modal set, and the ``.dat`` reader.

The deck reproduces the cantilever problem of the set: C3D20 bricks on the set's hex20 mesh,
isotropic elastic material with density, DOF 1–3 fixed at every node of the attachment region
(an RBE2 interface with A clamped fixes exactly those DOF), and one ``*FREQUENCY`` step.

Node order: meshio "hexahedron20" (the VTK quadratic hexahedron: corners 0–7, then mid-edges
0-1, 1-2, 2-3, 3-0, 4-5, 5-6, 6-7, 7-4, 0-4, 1-5, 2-6, 3-7) is the same sequence as Abaqus and
CalculiX C3D20 (corners 1–8, mid-edges 9–12 bottom, 13–16 top, 17–20 vertical), so the mapping
is the identity; only node and element numbers shift from 0- to 1-based.

Units: whatever the set uses, SI here (m, Pa, kg/m³ → Hz). CalculiX's participation factors
(``P A R T I C I P A T I O N   F A C T O R S`` in the .dat file) are Φᵀ M r over the free DOF
only, with Φ mass-normalized and r the rigid motions about the global origin (rotations in rad);
they omit the fixed nodes' mass, unlike the Eq 13 coupling M_AE = Φ_Eᵀ M_II Φ_R + Φ_Eᵀ M_IA.
"""

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from brm_kernel.atomic import replace_file
from brm_kernel.errors import ModalDataError, require

CELL_TYPES = {"hexahedron20": "C3D20"}  # meshio name → CalculiX element; node order identical
_PER_LINE = 16  # Abaqus/CalculiX: at most 16 entries per data line
_REAL = "{:.14g}".format  # ccx reads numbers from 20-character fields: 14 digits always fit


@dataclass(frozen=True)
class CalculixModes:
    """Frequency-step results read from a CalculiX ``.dat`` file (SI if the deck was SI).

    ``participation``: (n, 6) factors Φᵀ M r per mode, columns (tx, ty, tz, rx, ry, rz) about
    the global origin; ``effective_mass``: (n, 6) the squares CalculiX prints, when present."""

    eigenvalues: np.ndarray  # (n,) ω², rad²/s²
    omega_rad_s: np.ndarray  # (n,)
    frequencies_hz: np.ndarray  # (n,)
    participation: np.ndarray  # (n, 6)
    effective_mass: np.ndarray | None = None  # (n, 6)


def _rows(values, fmt) -> str:
    """Comma-separated data lines of at most 16 entries, each continued line ending in a comma."""
    chunks = [", ".join(fmt(v) for v in values[i:i + _PER_LINE]) for i in range(0, len(values), _PER_LINE)]
    return ",\n".join(chunks) + "\n"


def write_calculix_deck(path, points, cells, material: dict, fixed_nodes, n_modes: int,
                        cell_type: str = "hexahedron20", heading: str = "brm cantilever modes") -> None:
    """Write a C3D20 frequency deck: ``points`` (n, 3) m, ``cells`` (ne, 20) 0-based meshio order,
    ``material`` with keys youngs_modulus (Pa), poisson_ratio, density (kg/m³), ``fixed_nodes``
    0-based node indices whose DOF 1–3 are fixed, ``n_modes`` eigenpairs requested."""
    points = np.asarray(points, dtype=float)
    cells = np.asarray(cells)
    fixed = np.unique(np.asarray(fixed_nodes, dtype=np.int64))
    require(cell_type in CELL_TYPES, "cell_type", cell_type, f"one of {sorted(CELL_TYPES)}")
    require(points.ndim == 2 and points.shape[1] == 3 and np.all(np.isfinite(points)), "points",
             points.shape, "a finite (n_nodes, 3) array")
    require(cells.ndim == 2 and cells.size > 0 and cells.shape[1] == 20 and np.issubdtype(cells.dtype, np.integer)
             and cells.min() >= 0 and cells.max() < len(points), "cells", cells.shape,
             f"an integer (n_elements, 20) array of node indices 0..{len(points) - 1}")
    require(fixed.size > 0 and fixed.min() >= 0 and fixed.max() < len(points), "fixed_nodes",
             f"{fixed.size} nodes", f"at least one node index in 0..{len(points) - 1}")
    for key in ("youngs_modulus", "poisson_ratio", "density"):
        value = material.get(key)
        require(isinstance(value, (int, float, np.number)) and np.isfinite(value), f"material[{key!r}]",
                 value, "a finite number")
    require(isinstance(n_modes, (int, np.integer)) and not isinstance(n_modes, bool) and n_modes >= 1,
             "n_modes", n_modes, "an integer >= 1")

    out = [f"*HEADING\n{heading}\n", "*NODE, NSET=NALL\n"]
    ids = np.arange(1, len(points) + 1)
    out.append("".join(f"{i}, {_REAL(x)}, {_REAL(y)}, {_REAL(z)}\n" for i, (x, y, z) in zip(ids, points.tolist())))
    out.append(f"*ELEMENT, TYPE={CELL_TYPES[cell_type]}, ELSET=EALL\n")
    conn = np.column_stack([np.arange(1, len(cells) + 1), cells + 1])
    out.append("".join(f"{r[0]}, " + ", ".join(map(str, r[1:16])) + ",\n" + ", ".join(map(str, r[16:])) + "\n"
                       for r in conn.tolist()))
    out.append("*NSET, NSET=FIXED\n" + _rows((fixed + 1).tolist(), str))
    out.append("*BOUNDARY\nFIXED, 1, 3\n")
    out.append("*MATERIAL, NAME=MAT\n"
               f"*ELASTIC\n{_REAL(material['youngs_modulus'])}, {_REAL(material['poisson_ratio'])}\n"
               f"*DENSITY\n{_REAL(material['density'])}\n"
               "*SOLID SECTION, ELSET=EALL, MATERIAL=MAT\n")
    out.append(f"*STEP\n*FREQUENCY\n{int(n_modes)}\n*END STEP\n")
    replace_file(path, "".join(out).encode())


def export_calculix(path, modal_set, n_modes: int | None = None) -> None:
    """Write the CalculiX deck of a solid ``modal_set`` (shapes on a hexahedron20 mesh; material
    keys youngs_modulus, poisson_ratio, density; attachment["region_nodes"] 0-based), asking for
    ``n_modes`` modes (default: the set's own count)."""
    shapes = modal_set.shapes
    require(shapes is not None, "modal_set.shapes", None, "node-level shapes of an FE set")
    require("region_nodes" in modal_set.attachment, "modal_set.attachment", sorted(modal_set.attachment),
             "a dict with key 'region_nodes'")
    write_calculix_deck(path, shapes.points, shapes.cells, modal_set.material,
                        modal_set.attachment["region_nodes"], modal_set.n_modes if n_modes is None else n_modes,
                        cell_type=shapes.cell_type, heading=f"brm {modal_set.name} cantilever modes")


_NUMBER = r"[-+]?\d*\.?\d+(?:[Ee][-+]?\d+)?"


def _table(lines, title: str, n_cols: int) -> np.ndarray | None:
    """Rows ``mode c1 .. c_n_cols`` after the header ``title`` (spaced capitals) until the table ends."""
    start = next((i for i, ln in enumerate(lines) if ln.strip().replace(" ", "") == title.replace(" ", "")), None)
    if start is None:
        return None
    rows, pattern = [], re.compile(rf"^\s*(\d+)((?:\s+{_NUMBER}){{{n_cols}}})\s*$")
    for ln in lines[start + 1:]:
        m = pattern.match(ln)
        if m:
            rows.append([float(v) for v in m.group(2).split()])
        elif rows and ln.strip():
            break
    return np.array(rows)


def read_calculix_dat(path) -> CalculixModes:
    """Eigenvalues, frequencies and participation factors of the first frequency step in a
    CalculiX ``.dat`` file (format of ccx 2.20)."""
    with open(path) as f:
        lines = f.read().splitlines()
    eig = _table(lines, "EIGENVALUE OUTPUT", 4)
    part = _table(lines, "PARTICIPATION FACTORS", 6)
    if eig is None or eig.size == 0:
        raise ModalDataError("EIGENVALUE OUTPUT", "no eigenvalue table; expected a CalculiX .dat of a *FREQUENCY step", path)
    if part is None or part.shape[0] != eig.shape[0]:
        raise ModalDataError("PARTICIPATION FACTORS", f"expected one row per eigenvalue ({eig.shape[0]})", path)
    eff = _table(lines, "EFFECTIVE MODAL MASS", 6)
    return CalculixModes(eig[:, 0], eig[:, 1], eig[:, 2], part,
                         eff if eff is not None and eff.shape == part.shape else None)
