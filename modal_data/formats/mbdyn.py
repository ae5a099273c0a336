"""MBDyn modal element data (``.fem``) of a set: its cantilever modes about A.

Source document: the MBDyn input manual, "Modal Element Data / FEM File Format"
(``manual/input/modal-fem-format.tex``) and the ``modal`` joint (``elements.tex``). Free-format
text; ``**`` lines are comments; each record group starts with ``** RECORD GROUP <n>, <title>``
and holds the number of values the header fixes.

Written: RG1 header (``REV0 NNODES NMODES 0 0 0``: all modes normal), RG2 node labels, RG3/RG4
zero initial modal displacements and velocities, RG5–7 node coordinates, RG8 the mode shapes
(one ``**`` line per mode, then per node X Y Z RX RY RZ), RG9 the modal mass
diag(generalized_mass) (= 1 to round-off: unit modal mass), RG10 the modal stiffness
diag(generalized_stiffness) (= ω², rad²/s²), RG12 the global inertia from M_AR: mass (kg),
centre of mass (m) and the inertia tensor about it (kg·m², products with the minus sign inside,
``brm_kernel.rigid_body``); RG13 the modal damping matrix diag(2 ζ_k ω_k) (1/s, unit modal mass)
when a damping ratio is given (used with ``damping from file`` in the ``.mbd``); and the
rigid–elastic coupling invariants of the MBDyn technical manual (``tecman-modal.tex``,
Inv3 = Σ m_i U_i, Inv4 = Σ (m_i f_i × U_i + J_i V_i), 3 × NMODES each, f_i the node position in
the FEM frame): RG14 = Inv3 = M_AE[:, tx ty tz]ᵀ (kg^½) and RG15 = Inv4 = M_AE[:, rx ry rz]ᵀ
(kg^½·m), the consistent-mass projections of the set (about A, the FEM origin, unit modal mass).
Each is written as the manual lays it out: row 1 (x) over the modes, then row 2, then row 3.
They enter MBDyn's equations as M_xq = R₀ Inv3 and M_φq = R₀ Inv4: without them the modal
node's rigid motion would not excite the modes (the interface is A, whose shapes are zero).

Which MBDyn reads RG14/15: the development sources (``develop`` branch) since July 2019
(``modal.cc`` ``MODAL_RECORD_14``/``15``; binary cache format version 5), as built from source
today. The last tagged release, MBDyn 1.7.3 (October 2017), stops at RG13 and refuses the file
("RECORD GROUP 14" unhandled): for it, write with ``invariants=False`` (the coupling is then
lost, see below). MBDyn has no Debian 12 package and no wheel here, so the tests check the file
with a parser written from the manual's record-group description, not with MBDyn itself;
``examples/mbdyn/modal_body.mbd`` is a minimal input using it.

Nodes: every mesh node, labels ``1``…``n`` (1-based, as in the CalculiX deck and UFF), plus a
synthetic node ``A`` — the attachment point, which is not a mesh node — with zero mode shapes
(A is clamped in cantilever modes). FEM frame: the body frame translated to A (coordinates =
body-frame coordinates − A), so ``A`` is at the origin; in the ``.mbd`` file use
``origin node, "A"`` and, as the manual recommends for attached (clamped-interface) modes,
the modal node itself as the interface at A. Solid shapes have no rotations: RX RY RZ are 0.
Units: SI as in the set (the file has no unit fields).

What it does not write: RG11 (lumped nodal masses). A row-sum lumping of the consistent hex20 /
quad9 mass has negative entries (224 of 752 nodes of the coarse solid), and a positive HRZ
lumping misses the coupling invariants by 1–6 %, so neither is written; RG14/15 carry the exact
coupling instead (MBDyn builds invariants from RG11 only when RG11 is present). Not written
either: RG16–18 (Inv8, Inv5, Inv9: the change of inertia with the modal coordinates, second
order in the small deformations the linear model keeps) and RG19 (stress stiffening). Also not
carried: the constraint modes, M_AE itself beyond the invariants.
"""

from pathlib import Path

import numpy as np

from brm_kernel.atomic import replace_file
from brm_kernel.errors import require
from modal_data.formats.craig_bampton import modal_damping_ratios
from modal_data.modal_set import DOF_NAMES, ModalSet
from brm_kernel.rigid_body import mass_properties

A_LABEL = "A"
_REAL = "{:.16e}".format  # 17 significant digits: the doubles come back bit for bit


def _rows(values, per_line: int = 6) -> str:
    values = list(values)
    return "".join(" ".join(_REAL(v) for v in values[i:i + per_line]) + "\n" for i in range(0, len(values), per_line))


def mbdyn_text(modal_set: ModalSet, damping_ratio=None, *, invariants: bool = True) -> str:
    """The ``.fem`` text described in the module docstring; ``damping_ratio`` ζ per mode (scalar
    or (n,); None: no RG13); ``invariants=False`` leaves RG14/15 out (for MBDyn 1.7.3)."""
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
            _rows([mass], 1), _rows(cm, 3), "".join(_rows(r, 3) for r in inertia)]
    if damping_ratio is not None:
        c_modal = np.diag(2.0 * modal_damping_ratios(n, damping_ratio) * ms.omega_rad_s)
        out += ["** RECORD GROUP 13, MODAL DAMPING MATRIX: diag(2 zeta omega) (1/s)\n",
                "".join(_rows(r, n) for r in c_modal)]
    if invariants:
        for group, (name, cols, unit) in ((14, ("INVARIANT 3", slice(0, 3), "kg^0.5")),
                                          (15, ("INVARIANT 4", slice(3, 6), "kg^0.5 m"))):
            out += [f"** RECORD GROUP {group}, {name} = M_AE[:, {DOF_NAMES[cols][0]}..{DOF_NAMES[cols][-1]}]^T "
                    f"({unit}), rows x y z over the modes\n", "".join(_rows(r) for r in ms.M_AE[:, cols].T)]
    return "".join(out + ["** END OF FILE\n"])


def write_mbdyn(path, modal_set: ModalSet, damping_ratio=None, *, invariants: bool = True) -> Path:
    """Write :func:`mbdyn_text` to ``path`` (replaced whole); returns the path."""
    return replace_file(path, mbdyn_text(modal_set, damping_ratio, invariants=invariants)
                        .encode("ascii", errors="replace"))


def write_set(modal_set, out_dir, *, damping_ratio=None, fe_matrices=None) -> list[Path]:
    """The format registry's writer (modal_data.formats.Format.write): ``<name>.fem`` (RG13 when
    ``damping_ratio`` is given)."""
    return [write_mbdyn(Path(out_dir) / f"{modal_set.name}.fem", modal_set, damping_ratio)]
