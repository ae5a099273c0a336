"""Viewer and table exports of a modal set with shapes: VTU (ParaView) and CSV (pandas).

VTU (meshio): the mesh of ``shapes`` with, per mode k (1-based), the point-data vector field
``mode_kk`` (e.g. ``mode_01``: a stable name, so a saved ParaView state works for every set)
holding the translations tx ty tz of Φ_E (m·kg^-½) so ParaView's *Warp By Vector* shows the
shape, plus ``mode_kk_rot`` with the rotations rx ry rz (rad·kg^-½) where the shapes have 6
components; the constraint modes Φ_R as ``constraint_<dof>`` (translations per unit interface
motion, m/m or m/rad); ``node_id``, the 1-based node number (as in the CalculiX deck and UFF).
The VTK ``FieldData`` of the grid holds ``frequencies_hz`` (Hz), ``omega_rad_s`` (rad/s) and
``mode_types`` (the strings' UTF-8 bytes, each closed by a 0, as UInt8: VTK's String type would
make meshio refuse the file), one entry per mode (meshio writes no FieldData: it is added here).

CSV: one row per mode: mode (1-based), frequency_hz (Hz), omega_rad_s (rad/s), type, and per
coupling column the effective-mass fraction ``effective_mass_fraction_<dof>`` (M_AE[k, j]² /
M_AR[j, j], dimensionless) and its running sum ``cumulative_<dof>``. Floats are written with
repr precision: Python's ``float(text)`` recovers them bit for bit (as does ``pandas.read_csv``
in pandas ≥ 3; older pandas needs ``float_precision="round_trip"``).
"""

import io

import numpy as np

from brm_kernel.errors import require
from modal_data.modal_set import DOF_NAMES, ModalSet


def mode_field_name(k: int) -> str:
    """VTU field name of mode ``k`` (0-based): ``mode_01``."""
    return f"mode_{k + 1:02d}"


def vtu_mesh(modal_set: ModalSet) -> "meshio.Mesh":
    """The meshio mesh of the set's shapes with one vector field per mode (see module doc)."""
    s = modal_set.shapes
    require(s is not None, "modal_set.shapes", None, "ModeShapes (a VTU needs the mesh and the shapes)")
    point_data = {"node_id": np.arange(1, s.points.shape[0] + 1, dtype=np.int64)}
    for k in range(modal_set.n_modes):
        name = mode_field_name(k)
        point_data[name] = np.ascontiguousarray(s.phi_E[k, :, :3])
        if s.phi_E.shape[2] == 6:
            point_data[f"{name}_rot"] = np.ascontiguousarray(s.phi_E[k, :, 3:])
    for j, dof in enumerate(DOF_NAMES):
        point_data[f"constraint_{dof}"] = np.ascontiguousarray(s.phi_R[j, :, :3])
    import meshio  # imported on use: ``import modal_data`` stays light
    return meshio.Mesh(s.points, [(s.cell_type, s.cells)], point_data=point_data)


def text_array(name: str, values) -> str:
    """The strings ``values`` as one UInt8 array of their UTF-8 bytes, each closed by a 0
    (VTK's own String type would make meshio refuse the whole file)."""
    data = b"".join(v.encode() + b"\0" for v in values)
    return (f'<DataArray type="UInt8" Name="{name}" NumberOfTuples="{len(data)}" format="ascii">'
            + " ".join(str(b) for b in data) + "</DataArray>\n")


def field_data_xml(modal_set: ModalSet) -> str:
    """The ``<FieldData>`` block of the VTU (module doc): frequencies, ω (repr-exact) and mode types."""
    out = ["<FieldData>\n"]
    for name, values in (("frequencies_hz", modal_set.frequencies_hz), ("omega_rad_s", modal_set.omega_rad_s)):
        out.append(f'<DataArray type="Float64" Name="{name}" NumberOfTuples="{len(values)}" format="ascii">'
                   + " ".join(repr(float(v)) for v in values) + "</DataArray>\n")
    out.append(text_array("mode_types", list(modal_set.mode_types)))
    return "".join(out) + "</FieldData>\n"


def write_vtu_mesh(path, mesh: "meshio.Mesh", field_data: str) -> None:
    """Write ``mesh`` to ``path`` (VTU XML, binary, zlib; deterministic bytes) with the
    ``<FieldData>`` block ``field_data`` placed where VTK reads it (before the Piece)."""
    import meshio
    meshio.write(str(path), mesh, file_format="vtu")
    with open(path, "rb") as f:
        text = f.read().decode()
    marker = "<UnstructuredGrid>\n"
    require(marker in text, "vtu", path, "meshio's VTU layout with an <UnstructuredGrid> line")
    with open(path, "wb") as f:
        f.write(text.replace(marker, marker + field_data, 1).encode())


def write_vtu(path, modal_set: ModalSet) -> None:
    """Write :func:`vtu_mesh` and :func:`field_data_xml` of ``modal_set`` to ``path``."""
    write_vtu_mesh(path, vtu_mesh(modal_set), field_data_xml(modal_set))


def mode_columns(modal_set: ModalSet) -> dict:
    """The columns of :func:`mode_table`, in order: name -> one value per mode (no pandas)."""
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
    return table


def mode_table(modal_set: ModalSet) -> "pd.DataFrame":
    """One row per mode: mode, frequency_hz, omega_rad_s, type, fractions and cumulative."""
    import pandas as pd  # imported on use
    return pd.DataFrame(mode_columns(modal_set))


def csv_bytes(modal_set: ModalSet) -> bytes:
    """The CSV of :func:`mode_table` as UTF-8 bytes with '\\n' line ends."""
    buf = io.StringIO()
    mode_table(modal_set).to_csv(buf, index=False, lineterminator="\n")
    return buf.getvalue().encode("utf-8")
