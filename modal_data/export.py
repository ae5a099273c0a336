"""Viewer and table exports of a modal set with shapes: VTU (ParaView) and CSV (pandas).

VTU (meshio): the mesh of ``shapes`` with, per mode k (1-based), the point-data vector field
``mode_kk_<f>Hz`` (e.g. ``mode_01_12.2790Hz``) holding the translations tx ty tz of Φ_E
(m·kg^-½) so ParaView's *Warp By Vector* shows the shape, plus ``mode_kk_<f>Hz_rot`` with the
rotations rx ry rz (rad·kg^-½) where the shapes have 6 components; and the constraint modes
Φ_R as ``constraint_<dof>`` (translations per unit interface motion, m/m or m/rad).

CSV: one row per mode: mode (1-based), frequency_hz (Hz), omega_rad_s (rad/s), type, and per
coupling column the effective-mass fraction ``effective_mass_fraction_<dof>`` (M_AE[k, j]² /
M_AR[j, j], dimensionless) and its running sum ``cumulative_<dof>``. Floats are written with
repr precision: Python's ``float(text)`` recovers them bit for bit (as does ``pandas.read_csv``
in pandas ≥ 3; older pandas needs ``float_precision="round_trip"``).
"""

import io

import meshio
import numpy as np
import pandas as pd

from modal_data.errors import require
from modal_data.modal_set import DOF_NAMES, ModalSet


def mode_field_name(k: int, frequency_hz: float) -> str:
    """VTU field name of mode ``k`` (0-based) at ``frequency_hz``: ``mode_01_12.2790Hz``."""
    return f"mode_{k + 1:02d}_{frequency_hz:.4f}Hz"


def vtu_mesh(modal_set: ModalSet) -> meshio.Mesh:
    """The meshio mesh of the set's shapes with one vector field per mode (see module doc)."""
    s = modal_set.shapes
    require(s is not None, "modal_set.shapes", None, "ModeShapes (a VTU needs the mesh and the shapes)")
    point_data = {}
    for k, f in enumerate(modal_set.frequencies_hz):
        name = mode_field_name(k, float(f))
        point_data[name] = np.ascontiguousarray(s.phi_E[k, :, :3])
        if s.phi_E.shape[2] == 6:
            point_data[f"{name}_rot"] = np.ascontiguousarray(s.phi_E[k, :, 3:])
    for j, dof in enumerate(DOF_NAMES):
        point_data[f"constraint_{dof}"] = np.ascontiguousarray(s.phi_R[j, :, :3])
    return meshio.Mesh(s.points, [(s.cell_type, s.cells)], point_data=point_data)


def write_vtu(path, modal_set: ModalSet) -> None:
    """Write :func:`vtu_mesh` to ``path`` (VTU XML, binary, zlib; deterministic bytes)."""
    meshio.write(str(path), vtu_mesh(modal_set), file_format="vtu")


def mode_table(modal_set: ModalSet) -> pd.DataFrame:
    """One row per mode: mode, frequency_hz, omega_rad_s, type, fractions and cumulative."""
    table = {
        "mode": np.arange(1, modal_set.n_modes + 1),
        "frequency_hz": modal_set.frequencies_hz,
        "omega_rad_s": modal_set.omega_rad_s,
        "type": list(modal_set.mode_types),
    }
    emf = modal_set.effective_mass_fraction
    require(set(emf) == {"per_mode", "cumulative"}, "modal_set.effective_mass_fraction", sorted(emf),
            "{'per_mode', 'cumulative'} (see modal_data.effective_mass_fraction)")
    for part, prefix in (("per_mode", "effective_mass_fraction"), ("cumulative", "cumulative")):
        values = np.asarray(emf[part])
        for j, dof in enumerate(modal_set.coupling.columns):
            table[f"{prefix}_{dof}"] = values[:, j]
    return pd.DataFrame(table)


def csv_bytes(modal_set: ModalSet) -> bytes:
    """The CSV of :func:`mode_table` as UTF-8 bytes with '\\n' line ends."""
    buf = io.StringIO()
    mode_table(modal_set).to_csv(buf, index=False, lineterminator="\n")
    return buf.getvalue().encode("utf-8")
