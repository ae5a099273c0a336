"""MATLAB / Simulink ``.mat`` (level 5, scipy.io) of the Craig–Bampton model at A; its reader.

Source document: MathWorks "MAT-File Format" (level 5), written and read with
``scipy.io.savemat`` / ``loadmat``. Variables: the OP4 names (:mod:`modal_data.formats.op4`)
``MAA``, ``KAA``, ``BAA`` ((6 + n) square, DOF order A tx..rz then modes), ``DOFTAB``
((6 + n) × 2 id, component), ``POINTA`` (1 × 3, m, body frame), ``damping_ratio`` (1 × n),
and the strings ``units``, ``body``, ``name``, ``dof_names`` and ``description``.
In MATLAB: ``load('transmitter.solid.mat'); sys = mechss(MAA, BAA, KAA, ...)`` (or a
Simscape "Reduced Order Flexible Solid" with the interface frame at A).

What it cannot carry: mode shapes and mode types (as in OP4 and DMIG).
"""

from pathlib import Path

import numpy as np

from brm_kernel.atomic import replace_file
from modal_data.formats.craig_bampton import CraigBampton, craig_bampton, file_dof_table, from_craig_bampton, refuse
from modal_data.formats.units import unit_system
from modal_data.modal_set import DOF_NAMES

DESCRIPTION = ("Craig-Bampton model at A: MAA = [[M_AR, M_AE'], [M_AE, I]], KAA = diag(0_6, omega^2), "
               "BAA = diag(0_6, 2 zeta omega); DOF: A tx ty tz rx ry rz (body frame), then one modal "
               "coordinate per mode (unit modal mass)")


def mat_variables(cb: CraigBampton) -> dict:
    """The variables written (module doc)."""
    return {"MAA": cb.mass, "KAA": cb.stiffness, "BAA": cb.damping, "DOFTAB": cb.dof_table.astype(np.float64),
            "POINTA": np.asarray(cb.point_a, float).reshape(1, 3), "damping_ratio": cb.damping_ratio.reshape(1, -1),
            "units": cb.units, "body": cb.body, "name": cb.name, "dof_names": " ".join(DOF_NAMES),
            "description": DESCRIPTION}


def write_mat(path, cb: CraigBampton) -> Path:
    """Write :func:`mat_variables` of ``cb`` to ``path`` (replaced whole); returns the path."""
    import scipy.io  # on use: the format registry is read by every command

    return replace_file(path, writer=lambda tmp: scipy.io.savemat(tmp, mat_variables(cb), do_compression=False,
                                                                   oned_as="row"))


def write_set(modal_set, out_dir, *, damping_ratio=None, fe_matrices=None, layout=None,
              units: str = "SI") -> list[Path]:
    """The format registry's writer (modal_data.formats.Format.write): ``<name>.mat`` of the
    set's Craig–Bampton model with modal damping ζ ``damping_ratio``."""
    return [write_mat(Path(out_dir) / f"{modal_set.name}.mat", craig_bampton(modal_set, damping_ratio, layout, unit_system(units, "--units")))]


def _text(found: dict, key: str):
    v = found.get(key)
    return None if v is None or np.size(v) == 0 else str(np.asarray(v).ravel()[0]).strip()


def read_mat(path, *, body: str | None = None, units=None, point_a=None, dof_layout=None, normalize: bool = False):
    """A :class:`ModalSet` (source ``mat``) from a ``.mat`` with MAA, KAA, DOFTAB (optional
    BAA, POINTA, units, body; else the arguments of the same names; ``dof_layout`` for a file
    without DOFTAB, as :func:`~modal_data.formats.op4.read_op4`)."""
    import scipy.io

    try:
        found = scipy.io.loadmat(str(path))
    except NotImplementedError:  # scipy reads MAT 4 to 7.2, not the HDF5-based 7.3
        refuse("mat", "file", "is a MATLAB 7.3 (HDF5) file; allowed: MAT versions 4 to 7.2 (save with -v7)", path)
    except (OSError, ValueError, TypeError, scipy.io.matlab.MatReadError) as e:
        refuse("mat", "file", f"not a readable MAT file ({e})", path)
    for key in ("MAA", "KAA"):
        if key not in found:
            refuse("mat", key, f"not in the file (variables: {sorted(k for k in found if not k.startswith('__'))})", path)
    shape = np.shape(found["MAA"])  # a text or struct MAA is refused by from_craig_bampton, not here
    table = file_dof_table("mat", found.get("DOFTAB"), dof_layout, shape[0] if len(shape) == 2 else 0, path)
    units = _text(found, "units") or units
    body = _text(found, "body") or body
    if not body:
        refuse("mat", "body", "missing: no 'body' variable and no body given", path)
    if "POINTA" not in found and point_a is None:
        refuse("mat", "POINTA", "missing: no POINTA variable and no point_a given (A's coordinates, m)", path)
    return from_craig_bampton(found["MAA"], found["KAA"], table, source="mat", body=body,
                              units=units, point_a=point_a,
                              file_point=np.ravel(found["POINTA"]) if "POINTA" in found else None, damping=found.get("BAA"), normalize=normalize, file=path,
                              provenance={"file": Path(path).name})
