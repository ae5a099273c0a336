"""The MBDyn ``.fem`` read by a parser written here from the MBDyn input manual's description
("FEM File Format": ``**`` comments, ``** RECORD GROUP n`` starts a group whose value count
the RG1 header fixes, one comment line before each mode in RG8), with the checks MBDyn's
ReadModal makes: RG1 first, no group twice, counts as the header says, RG1, 2, 5–10 present,
the origin/interface node label in RG2; and RG12 = M_AR as mass, centre of mass, inertia."""

import re

import numpy as np
import pytest

from modal_data.formats import export
from brm_kernel.rigid_body import rigid_mass_matrix
from tests.fixtures.modal_sets import hex20_set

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
              10: n_modes**2, 12: 13}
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
