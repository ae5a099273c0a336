"""The MBDyn ``.fem`` read by a parser written here from the MBDyn input manual's description
("FEM File Format": ``**`` comments, ``** RECORD GROUP n`` starts a group whose value count
the RG1 header fixes, one comment line before each mode in RG8), with the checks MBDyn's
ReadModal makes: RG1 first, no group twice, counts as the header says, RG1, 2, 5–10 present,
the origin/interface node label in RG2; and RG12 = M_AR as mass, centre of mass, inertia; RG14/15
= the manual's invariants Inv3 = Σ m_i U_i, Inv4 = Σ (m_i f_i × U_i + J_i V_i), computed here
from the file's own nodes and shapes and the chain's lumped masses; RG13 = diag(2ζω); the
example ``.mbd`` names what the file holds."""

import re

import numpy as np
import pytest

from pathlib import Path

from modal_data.formats import export
from brm_kernel.rigid_body import rigid_mass_matrix
from modal_data.formats.mbdyn import mbdyn_text
from tests.fixtures.modal_sets import NODE_MASS_KG, NODE_ROTARY_INERTIA_KG_M2, build_fe_set, hex20_set

EXAMPLE = Path(__file__).resolve().parents[3] / "examples" / "mbdyn" / "modal_body.mbd"

REQUIRED = (1, 2, 5, 6, 7, 8, 9, 10)
_GROUP = re.compile(r"^\*\*\s*RECORD GROUP\s+(\S+?)\s*(,.*)?$")


def parse_fem(text: str) -> dict:
    """{group: tokens} (RG8: a list of per-mode token lists), checking what MBDyn checks."""
    groups, order, current, rg8_comment_seen = {}, [], None, False
    for line in text.splitlines():
        m = _GROUP.match(line.strip())
        if m:
            number = int(m.group(1))  # a malformed number raises, as MBDyn refuses it
            assert number not in groups, f"RECORD GROUP {number} twice"
            assert order or number == 1, "RECORD GROUP 1 must come first"
            order.append(number)
            current = number
            groups[number] = []
            continue
        if line.strip().startswith("**"):
            if current == 8:
                groups[8].append([])  # a mode starts at its comment line
                rg8_comment_seen = True
            continue
        if current is None or not line.strip():
            continue
        tokens = line.split()
        if current == 8:
            assert rg8_comment_seen, "mode shape without its '**' line"
            groups[8][-1].extend(tokens)
        else:
            groups[current].extend(tokens)
    missing = [g for g in REQUIRED if g not in groups]
    assert not missing, f"incomplete input file: record group {missing[0]} missing"
    rev, n_nodes, n_normal, n_attached, n_constraint, n_rejected = groups[1]
    n_nodes, n_modes = int(n_nodes), int(n_normal) + int(n_attached) + int(n_constraint) - int(n_rejected)
    counts = {2: n_nodes, 3: n_modes, 4: n_modes, 5: n_nodes, 6: n_nodes, 7: n_nodes, 9: n_modes**2,
              10: n_modes**2, 12: 13, 13: n_modes**2, 14: 3 * n_modes, 15: 3 * n_modes}
    unknown = set(groups) - set(counts) - {1, 8}
    assert not unknown, f"RECORD GROUP {sorted(unknown)} unhandled"
    for g, want in counts.items():
        if g in groups:
            assert len(groups[g]) == want, f"is bogus (RECORD GROUP {g}): {len(groups[g])} values, expected {want}"
    modes = [m for m in groups[8] if m]
    assert len(modes) == n_modes and all(len(m) == 6 * n_nodes for m in modes), "is bogus (RECORD GROUP 8)"
    out = {"labels": groups[2], "n_modes": n_modes,
           "xyz": np.column_stack([np.array(groups[g], float) for g in (5, 6, 7)]),
           "shapes": np.array(modes, float).reshape(n_modes, n_nodes, 6),
           "M": np.array(groups[9], float).reshape(n_modes, n_modes),
           "K": np.array(groups[10], float).reshape(n_modes, n_modes)}
    if 12 in groups:
        v = np.array(groups[12], float)
        out["mass"], out["cg"], out["J"] = v[0], v[1:4], v[4:].reshape(3, 3)
    if 13 in groups:  # column-major NMODES × NMODES
        out["C"] = np.array(groups[13], float).reshape(n_modes, n_modes).T
    for g, name in ((14, "Inv3"), (15, "Inv4")):  # 3 × NMODES: row x over the modes, then y, then z
        if g in groups:
            out[name] = np.array(groups[g], float).reshape(3, n_modes)
    return out


@pytest.mark.parametrize("kind", ["beam", "solid"])
def test_fem_file_parsed_from_the_manual(tmp_path, fe_set, kind):
    ms = fe_set if kind == "beam" else hex20_set(fe_set, seed=5)
    (path,) = export(ms, "mbdyn", tmp_path)
    f = parse_fem(path.read_text())
    s = ms.shapes
    n_nodes = len(s.points)
    assert f["labels"] == [str(i + 1) for i in range(n_nodes)] + ["A"]  # the origin node exists in RG2
    a = np.asarray(ms.coupling.coordinates)
    np.testing.assert_array_equal(f["xyz"][:-1], s.points - a)
    np.testing.assert_array_equal(f["xyz"][-1], 0.0)
    n_comp = s.phi_E.shape[2]
    np.testing.assert_array_equal(f["shapes"][:, :-1, :n_comp], s.phi_E)
    assert not f["shapes"][:, :-1, n_comp:].any() and not f["shapes"][:, -1].any()  # A clamped
    np.testing.assert_array_equal(f["M"], np.diag(ms.generalized_mass))
    np.testing.assert_allclose(np.diag(f["K"]), ms.omega_rad_s**2, rtol=1e-12)  # k_ii = ω_i² m_ii
    assert not (f["K"] - np.diag(np.diag(f["K"]))).any()
    # RG12 reduced from M_AR: rebuilding the 6 × 6 about A from mass, CG and J gives M_AR back
    rebuilt = rigid_mass_matrix(f["mass"], f["cg"], f["J"])
    np.testing.assert_allclose(rebuilt, ms.M_AR, rtol=0, atol=1e-12 * np.abs(ms.M_AR).max())
    np.testing.assert_array_equal(f["J"], f["J"].T)


def test_parser_catches_a_bogus_count(tmp_path, fe_set):
    (path,) = export(fe_set, "mbdyn", tmp_path)
    text = path.read_text().replace("** RECORD GROUP 9, MODAL MASS MATRIX\n", "** RECORD GROUP 9, MODAL MASS MATRIX\n0\n")
    with pytest.raises(AssertionError, match="RECORD GROUP 9"):
        parse_fem(text)


def test_invariants_from_the_manual_definitions(tmp_path, fe_set):
    """The chain has lumped node masses (m_i, J_i), so the tecman's sums can be taken over the
    file's own RG5–7 positions f_i (FEM frame: origin A) and RG8 shapes U_i, V_i."""
    (path,) = export(fe_set, "mbdyn", tmp_path, damping_ratio=0.005)
    f = parse_fem(path.read_text())
    U, V, pos = f["shapes"][:, :, :3], f["shapes"][:, :, 3:], f["xyz"]
    inv3 = NODE_MASS_KG * U.sum(axis=1).T  # Σ m_i U_i, 3 × NMODES
    inv4 = (NODE_MASS_KG * np.cross(pos[None], U).sum(axis=1) + NODE_ROTARY_INERTIA_KG_M2 * V.sum(axis=1)).T
    scale = np.abs(fe_set.M_AE).max()
    assert np.abs(inv3).max() > 1e-3 * scale and np.abs(inv4).max() > 1e-3 * scale  # a real coupling
    np.testing.assert_allclose(f["Inv3"], inv3, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(f["Inv4"], inv4, rtol=0, atol=1e-12 * scale)
    np.testing.assert_array_equal(f["Inv3"], fe_set.M_AE[:, :3].T)  # and they are our M_AE, transposed
    np.testing.assert_array_equal(f["Inv4"], fe_set.M_AE[:, 3:].T)
    np.testing.assert_allclose(f["C"], np.diag(2 * 0.005 * fe_set.omega_rad_s), rtol=1e-15, atol=0)


def test_without_damping_or_invariants(fe_set):
    f = parse_fem(mbdyn_text(fe_set, invariants=False))  # the file MBDyn 1.7.3 reads
    assert not {"C", "Inv3", "Inv4"} & set(f)


def test_example_mbd_names_what_the_fem_holds(tmp_path):
    """The example's modal joint: its .fem name, ``origin node`` label and mode count are those
    of the transmitter solid's export (a 10-mode set), and its syntax keeps the manual's order."""
    text = EXAMPLE.read_text()
    ms = hex20_set(build_fe_set(n_modes=10), 3)
    (path,) = export(ms, "mbdyn", tmp_path, damping_ratio=0.005)
    f = parse_fem(path.read_text())
    fem_name = re.search(r'^\s*"([^"]+\.fem)"', text, re.M).group(1)
    assert fem_name == path.name
    assert re.search(r'origin node, "([^"]+)"', text).group(1) in f["labels"]
    n_modes = int(re.search(r"N_MODES = (\d+);", text).group(1))
    assert n_modes <= f["n_modes"]
    joint = re.search(r"joint: MODAL_BODY, modal, MODAL_NODE,(.*?);", text, re.S).group(1)
    order = [joint.index(w) for w in ("N_MODES", "from file", "damping from file", fem_name, "origin node")]
    assert order == sorted(order) and "C" in f  # damping from file needs RECORD GROUP 13
    for section in ("data", "initial value", "control data", "nodes", "elements"):
        assert text.count(f"begin: {section};") == 1 and text.count(f"end: {section};") == 1
