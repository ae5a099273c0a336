"""ParaView series of a set's modes: one ``.pvd`` collection and one VTU per mode.

Source documents: VTK "VTK File Formats" (XML UnstructuredGrid ``.vtu``; ``Collection``
``.pvd`` whose ``DataSet`` entries carry a ``timestep``). ParaView opens ``<name>.pvd`` as a
time series whose "time" is the mode number 1…n, so stepping through time steps through the
modes with one stable field: every ``<name>.modes/mode_kk.vtu`` holds the mesh, ``node_id``
(1-based) and the point field ``mode_shape`` (tx ty tz of Φ_E, m·kg^-½; ``mode_shape_rot`` rx ry
rz, rad·kg^-½, for 6-component shapes), and the FieldData ``mode`` (k), ``frequency_hz`` (Hz),
``omega_rad_s`` (rad/s) and ``mode_type`` (UTF-8 bytes closed by 0). Units SI, body frame.

What it cannot carry: the coupling M_AE, M_AR and the constraint modes (they are in the set's
own VTU and JSON); the mode number is the time value (degenerate pairs share a frequency, so
the frequency cannot be the time).
"""

from pathlib import Path

import numpy as np

from brm_kernel.atomic import staged_files
from brm_kernel.errors import require
from modal_data.export import text_array, mode_field_name, write_vtu_mesh
from modal_data.modal_set import ModalSet


def _mode_field_data(modal_set: ModalSet, k: int) -> str:
    f, w = float(modal_set.frequencies_hz[k]), float(modal_set.omega_rad_s[k])
    rows = [f'<DataArray type="Int64" Name="mode" NumberOfTuples="1" format="ascii">{k + 1}</DataArray>\n',
            f'<DataArray type="Float64" Name="frequency_hz" NumberOfTuples="1" format="ascii">{f!r}</DataArray>\n',
            f'<DataArray type="Float64" Name="omega_rad_s" NumberOfTuples="1" format="ascii">{w!r}</DataArray>\n',
            text_array("mode_type", [modal_set.mode_types[k]])]
    return "<FieldData>\n" + "".join(rows) + "</FieldData>\n"


def pvd_text(files) -> str:
    """The ``.pvd`` collection of ``files`` (relative paths), time step = 1, 2, …"""
    entries = "".join(f'<DataSet timestep="{k + 1}" group="" part="0" file="{f}"/>\n' for k, f in enumerate(files))
    return ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n'
            f"<Collection>\n{entries}</Collection>\n</VTKFile>\n")


def write_mode_series(out_dir, modal_set: ModalSet) -> list[Path]:
    """Write ``<name>.modes/mode_kk.vtu`` for every mode, then ``<name>.pvd`` (module doc),
    into the existing directory ``out_dir``; returns the paths (pvd first)."""
    s = modal_set.shapes
    require(s is not None, "modal_set.shapes", None, "ModeShapes (a VTU series needs the mesh and the shapes)")
    import meshio  # on use: reading a set through the format registry needs no meshio

    out_dir = Path(out_dir)
    sub = out_dir / f"{modal_set.name}.modes"
    sub.mkdir(exist_ok=True)
    node_id = np.arange(1, s.points.shape[0] + 1, dtype=np.int64)
    names = []
    with staged_files(sub) as stage:
        for k in range(modal_set.n_modes):
            data = {"node_id": node_id, "mode_shape": np.ascontiguousarray(s.phi_E[k, :, :3])}
            if s.phi_E.shape[2] == 6:
                data["mode_shape_rot"] = np.ascontiguousarray(s.phi_E[k, :, 3:])
            mesh = meshio.Mesh(s.points, [(s.cell_type, s.cells)], point_data=data)
            name = f"{mode_field_name(k)}.vtu"
            stage(name, writer=lambda tmp, m=mesh, k=k: write_vtu_mesh(tmp, m, _mode_field_data(modal_set, k)))
            names.append(name)
    pvd = out_dir / f"{modal_set.name}.pvd"
    with staged_files(out_dir) as stage:
        stage(pvd.name, pvd_text([f"{sub.name}/{n}" for n in names]).encode())
    return [pvd] + [sub / n for n in names]


def write_set(modal_set, out_dir, *, damping_ratio=None, fe_matrices=None) -> list[Path]:
    """The format registry's writer (modal_data.formats.Format.write): :func:`write_mode_series`."""
    return write_mode_series(out_dir, modal_set)
