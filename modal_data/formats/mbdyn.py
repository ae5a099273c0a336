"""MBDyn modal element data (``.fem``) of a set: its cantilever modes about A.

Source document: the MBDyn input manual, "Modal Element Data / FEM File Format"
(``manual/input/modal-fem-format.tex``) and the ``modal`` joint (``elements.tex``). Free-format
text; ``**`` lines are comments; each record group starts with ``** RECORD GROUP <n>, <title>``
and holds the number of values the header fixes.

Written: RG1 header (``REV0 NNODES NMODES 0 0 0``: all modes normal), RG2 node labels, RG3/RG4
zero initial modal displacements and velocities, RG5–7 node coordinates, RG8 the mode shapes
(one ``**`` line per mode, then per node X Y Z RX RY RZ), RG9 the modal mass
diag(generalized_mass) (= 1 to round-off: unit modal mass), RG10 the modal stiffness
diag(generalized_stiffness) (= ω², rad²/s²), and RG12 the global inertia from
M_AR: mass (kg), centre of mass (m) and the inertia tensor about it (kg·m², products with the
minus sign inside, ``brm_kernel.rigid_body``).

Nodes: every mesh node, labels ``1``…``n`` (1-based, as in the CalculiX deck and UFF), plus a
synthetic node ``A`` — the attachment point, which is not a mesh node — with zero mode shapes
(A is clamped in cantilever modes). FEM frame: the body frame translated to A (coordinates =
body-frame coordinates − A), so ``A`` is at the origin; in the ``.mbd`` file use
``origin node, "A"`` and, as the manual recommends for attached (clamped-interface) modes,
the modal node itself as the interface at A. Solid shapes have no rotations: RX RY RZ are 0.
Units: SI as in the set (the file has no unit fields).

What it does not write: RG11 (lumped nodal masses). A row-sum lumping of the consistent hex20 /
quad9 mass has negative entries (224 of 752 nodes of the coarse solid), and a positive HRZ
lumping misses the coupling invariants by 1–6 %, so neither is written. Consequence, stated:
MBDyn computes the rigid–elastic coupling invariants Inv3 = Σ m_i U_i and Inv4 only from RG11,
so with this file its modal body has RG12's rigid inertia and the modes but no inertial coupling
between them; in our terms Inv3 = M_AEᵀ[tx ty tz] and Inv4 = M_AEᵀ[rx ry rz] (about A, unit
modal mass), which newer MBDyn versions read from record groups 14 and 15 — not written here
because that format revision could not be checked against a running MBDyn. Also not carried:
modal damping (give ``damping`` in the ``.mbd``), the constraint modes, M_AE itself.
"""

from pathlib import Path

import numpy as np

from brm_kernel.atomic import replace_file
from brm_kernel.errors import require
from modal_data.modal_set import DOF_NAMES, ModalSet
from brm_kernel.rigid_body import mass_properties

A_LABEL = "A"
_REAL = "{:.16e}".format  # 17 significant digits: the doubles come back bit for bit


def _rows(values, per_line: int = 6) -> str:
    values = list(values)
    return "".join(" ".join(_REAL(v) for v in values[i:i + per_line]) + "\n" for i in range(0, len(values), per_line))


def mbdyn_text(modal_set: ModalSet) -> str:
    """The ``.fem`` text described in the module docstring."""
    ms, s = modal_set, modal_set.shapes
    require(s is not None, "modal_set.shapes", None, "ModeShapes (the .fem holds nodal mode shapes)")
    c = ms.coupling
    require(c.point == "A" and c.frame == "body" and tuple(c.columns) == DOF_NAMES and ms.M_AR is not None,
            f"{ms.name}.coupling", (c.point, c.frame, tuple(c.columns)), "an FE set about A with a 6 × 6 M_AR")
    n, n_nodes = ms.n_modes, s.points.shape[0] + 1
    xyz = np.vstack([s.points - np.asarray(c.coordinates), np.zeros((1, 3))])
    shapes = np.zeros((n, n_nodes, 6))
    shapes[:, :-1, :s.phi_E.shape[2]] = s.phi_E
    mass, cm, inertia = mass_properties(ms.M_AR)
    labels = [str(i + 1) for i in range(n_nodes - 1)] + [A_LABEL]
    out = [f"** MBDyn MODAL DATA FILE: brm {ms.name}, cantilever modes about A (modal_data.formats.mbdyn)\n",
           f"** NODE SET \"ALL\" plus the synthetic interface node \"{A_LABEL}\" (last); FEM frame = body frame "
           "translated to A; SI units\n",
           "** RECORD GROUP 1, HEADER\n",
           "**   REVISION, NODE, NORMAL, ATTACHMENT, CONSTRAINT, REJECTED MODES\n",
           f"REV0 {n_nodes} {n} 0 0 0\n",
           "** RECORD GROUP 2, FINITE ELEMENT NODE LIST\n",
           "".join(" ".join(labels[i:i + 10]) + "\n" for i in range(0, n_nodes, 10)),
           "** RECORD GROUP 3, INITIAL MODAL DISPLACEMENTS\n", _rows(np.zeros(n)),
           "** RECORD GROUP 4, INITIAL MODAL VELOCITIES\n", _rows(np.zeros(n))]
    for axis, name in enumerate("XYZ"):
        out += [f"** RECORD GROUP {5 + axis}, NODAL {name} COORDINATES\n", _rows(xyz[:, axis], 1)]
    out.append("** RECORD GROUP 8, MODE SHAPES\n")
    for k in range(n):
        out += [f"**    NORMAL MODE SHAPE #  {k + 1}  ({float(ms.frequencies_hz[k])!r} Hz, {ms.mode_types[k]})\n",
                "".join(_rows(row) for row in shapes[k])]
    out += ["** RECORD GROUP 9, MODAL MASS MATRIX\n", "".join(_rows(r, n) for r in np.diag(ms.generalized_mass)),
            "** RECORD GROUP 10, MODAL STIFFNESS MATRIX\n", "".join(_rows(r, n) for r in np.diag(ms.generalized_stiffness)),
            "** RECORD GROUP 12, GLOBAL INERTIA: mass (kg), centre of mass (m), inertia about it (kg m^2)\n",
            _rows([mass], 1), _rows(cm, 3), "".join(_rows(r, 3) for r in inertia),
            "** END OF FILE\n"]
    return "".join(out)


def write_mbdyn(path, modal_set: ModalSet) -> Path:
    """Write :func:`mbdyn_text` to ``path`` (replaced whole); returns the path."""
    return replace_file(path, mbdyn_text(modal_set).encode("ascii", errors="replace"))


def write_set(modal_set, out_dir, *, damping_ratio=None, fe_matrices=None) -> list[Path]:
    """The format registry's writer (modal_data.formats.Format.write): ``<name>.fem``."""
    return [write_mbdyn(Path(out_dir) / f"{modal_set.name}.fem", modal_set)]
