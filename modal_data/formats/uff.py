"""Universal File Format (``.uff``) of a set's mode shapes, for test–analysis correlation tools.

Source document: the I-DEAS / Siemens "Universal File Datasets" descriptions of datasets 164
(units), 2411 (nodes, double precision), 2412 (elements) and 55 (data at nodes). Each dataset
sits between two ``    -1`` lines and starts with its number (I6).

- 164: units code 1 (SI: m, kg, s, N), conversion factors 1, temperature mode 2 (absolute).
- 2411: per node ``label, export CS, displacement CS, colour`` (4I10; CS 0 = the global system,
  here the body frame), coordinates 3D25.16 (m, full double precision). Labels are **1-based**:
  node i of the modal set's npz is label i + 1 (the CalculiX deck numbers them the same way).
- 2412: the elements' corner topology only (6I10 header, 8I10 node labels): hexahedron20 →
  linear brick (descriptor 115, the 8 corners), quad9 → thin-shell linear quadrilateral (94, the
  4 corners), line → rod (11, with its orientation record) — a wireframe for display; the mid-side
  and centre nodes are still in 2411 and carry shapes in 55.
- 55, one per mode: normal mode analysis (analysis type 2), displacement (specific data type 8),
  real (data type 2); 3 values per node (translations, m·kg^-½) for the solid, 6 (plus rotations,
  rad·kg^-½) for beam and shell; record 8 holds the frequency (Hz), the modal mass (1: unit modal
  mass, stated), the viscous damping ratio (ζ, default 0) and the hysteretic one (0).

Precision: dataset 55's values are printed E13.5, i.e. **6 significant digits** (frequencies
come back as e.g. 12.3461 Hz); coordinates in 2411 are full double precision.

What it cannot carry: the coupling M_AE / M_AR and the constraint modes (not nodal test data).
"""

from pathlib import Path

import numpy as np

from brm_kernel.atomic import replace_file
from brm_kernel.errors import require
from modal_data.formats.craig_bampton import modal_damping_ratios
from modal_data.modal_set import ModalSet

DELIMITER = f"{-1:6d}\n"
# meshio cell type → (UFF FE descriptor id, corner nodes kept)
ELEMENTS = {"hexahedron20": (115, 8), "hexahedron": (115, 8), "quad9": (94, 4), "quad8": (94, 4),
            "quad": (94, 4), "line": (11, 2)}
BEAM_DESCRIPTORS = (11, 21, 22, 23, 24)  # these carry the extra orientation record
UNITS_CODE_SI, TEMPERATURE_ABSOLUTE = 1, 2
ANALYSIS_NORMAL_MODE, SPECIFIC_DISPLACEMENT, DATA_REAL = 2, 8, 2
DATA_CHARACTERISTIC = {3: 2, 6: 3}  # values per node → 3 DOF translation / 6 DOF


def _e13(values) -> str:
    """6E13.5 lines."""
    values = list(values)
    return "".join("".join(f"{v:13.5E}" for v in values[i:i + 6]) + "\n" for i in range(0, len(values), 6))


def _labels(values) -> str:
    """8I10 lines."""
    values = list(values)
    return "".join("".join(f"{v:10d}" for v in values[i:i + 8]) + "\n" for i in range(0, len(values), 8))


def uff_text(modal_set: ModalSet, damping_ratio=None) -> str:
    """Datasets 164, 2411, 2412 and one 55 per mode (module doc)."""
    s = modal_set.shapes
    require(s is not None, "modal_set.shapes", None, "ModeShapes (UFF holds nodal shapes)")
    require(s.cell_type in ELEMENTS, "shapes.cell_type", s.cell_type, f"one of {sorted(ELEMENTS)}")
    n, n_nodes, n_comp = modal_set.n_modes, s.points.shape[0], s.phi_E.shape[2]
    zeta = modal_damping_ratios(n, damping_ratio)
    out = [DELIMITER, f"{164:6d}\n", f"{UNITS_CODE_SI:10d}{'SI: m kg s N':<20s}{TEMPERATURE_ABSOLUTE:10d}\n",
           ("{:25.16E}" * 3 + "\n{:25.16E}\n").format(1.0, 1.0, 1.0, 273.15).replace("E", "D"), DELIMITER]
    out += [DELIMITER, f"{2411:6d}\n"]
    for i, (x, y, z) in enumerate(s.points.tolist()):
        out.append(f"{i + 1:10d}{0:10d}{0:10d}{1:10d}\n{x:25.16E}{y:25.16E}{z:25.16E}\n")
    out.append(DELIMITER)
    descriptor, corners = ELEMENTS[s.cell_type]
    out += [DELIMITER, f"{2412:6d}\n"]
    for e, cell in enumerate(np.asarray(s.cells)[:, :corners].tolist()):
        out.append(f"{e + 1:10d}{descriptor:10d}{1:10d}{1:10d}{7:10d}{corners:10d}\n")
        if descriptor in BEAM_DESCRIPTORS:
            out.append(f"{0:10d}{0:10d}{0:10d}\n")
        out.append(_labels(c + 1 for c in cell))
    out.append(DELIMITER)
    for k in range(n):
        out += [DELIMITER, f"{55:6d}\n",
                f"{'brm ' + modal_set.name + ' cantilever normal modes':<80s}\n",
                f"{f'mode {k + 1} of {n}: {modal_set.mode_types[k]}':<80s}\n",
                f"{'shapes per unit modal coordinate: m*kg^-1/2, rad*kg^-1/2 (unit modal mass)':<80s}\n",
                f"{f'frequency {float(modal_set.frequencies_hz[k])!r} Hz':<80s}\n",
                f"{'body frame, SI':<80s}\n",
                f"{1:10d}{ANALYSIS_NORMAL_MODE:10d}{DATA_CHARACTERISTIC[n_comp]:10d}{SPECIFIC_DISPLACEMENT:10d}"
                f"{DATA_REAL:10d}{n_comp:10d}\n",
                f"{2:10d}{4:10d}{1:10d}{k + 1:10d}\n",
                _e13([modal_set.frequencies_hz[k], 1.0, zeta[k], 0.0])]
        phi = s.phi_E[k]
        out += [f"{i + 1:10d}\n{_e13(phi[i])}" for i in range(n_nodes)]
        out.append(DELIMITER)
    return "".join(out)


def write_uff(path, modal_set: ModalSet, damping_ratio=None) -> Path:
    """Write :func:`uff_text` to ``path`` (replaced whole); returns the path."""
    return replace_file(path, uff_text(modal_set, damping_ratio).encode("ascii"))


def write_set(modal_set, out_dir, *, damping_ratio=None, fe_matrices=None) -> list[Path]:
    """The format registry's writer (modal_data.formats.Format.write): ``<name>.uff`` with modal
    damping ζ ``damping_ratio``."""
    return [write_uff(Path(out_dir) / f"{modal_set.name}.uff", modal_set, damping_ratio)]
