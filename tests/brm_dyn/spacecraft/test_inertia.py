"""II.B.1 inertia against the thesis formula evaluated by hand from the Figure 11 geometry."""

import numpy as np
import pytest

from brm_dyn.errors import InertiaError
from brm_dyn.spacecraft.inertia import rigid_body_from_mass_matrix, spacecraft_inertia
from brm_dyn.spacecraft.layout import load_layout
from brm_dyn.freefree.thesis_case import figure11_rigid_bodies
from brm_dyn.spacecraft.transforms import transform_to_body
from brm_kernel.thesis import FIGURE11

RI, RO, L = 1.573 / 2, 2.360 / 2, 4.0


def _thesis_formula(alpha):
    """I_S = I_τ + ᵗC^ρ I′_ρ ^ρC^ᵗ + m_τ[…] + m_ρ[…] written out as the thesis prints it."""
    layout = load_layout()
    out = np.zeros((3, 3))
    for body in ("transmitter", "receiver"):
        m = FIGURE11[body].mass_kg
        ixx = m * (3 * (RO**2 + RI**2) + L**2) / 12
        izz = m * (RO**2 + RI**2) / 2
        I = np.diag([ixx, ixx, izz])
        x, y, z = layout.placement(body).origin_m + [0.0, 0.0, L / 2]
        pa = m * np.array([[y * y + z * z, -x * y, -x * z], [-x * y, z * z + x * x, -y * z],
                           [-x * z, -y * z, x * x + y * y]])
        if body == "receiver":
            c, s = np.cos(alpha), np.sin(alpha)
            C = np.array([[1, 0, 0], [0, c, s], [0, -s, c]])  # ^ρC^τ
            I, pa = C.T @ I @ C, C.T @ pa @ C
        out += I + pa
    return out


@pytest.mark.parametrize("alpha", [0.0, 0.4, np.pi / 2, 2.9])
def test_spacecraft_inertia_matches_thesis_formula(alpha):
    si = spacecraft_inertia(load_layout(), figure11_rigid_bodies(), [alpha])
    np.testing.assert_allclose(si.I_S[0], _thesis_formula(alpha), rtol=1e-12, atol=1e-9)
    assert si.mass_kg == pytest.approx(sum(p.mass_kg for p in FIGURE11.values()))


def test_inertia_from_mass_matrix_round_trip_and_about_b_star():
    rigid = figure11_rigid_bodies()
    back = {b: rigid_body_from_mass_matrix(r.rigid_mass_about_reference()) for b, r in rigid.items()}
    for b in rigid:
        assert back[b].mass_kg == pytest.approx(rigid[b].mass_kg, rel=1e-14)
        np.testing.assert_allclose(back[b].cm_offset_m, [0, 0, L / 2], atol=1e-13)
        np.testing.assert_allclose(back[b].inertia_cm, rigid[b].inertia_cm, rtol=1e-12)
    alpha = np.linspace(0, np.pi, 7)
    zero = {b: np.zeros((1, 6)) for b in rigid}
    system = transform_to_body(load_layout(), {b: r.rigid_mass_about_reference() for b, r in rigid.items()},
                               zero, alpha)
    si = spacecraft_inertia(load_layout(), back, alpha)
    np.testing.assert_allclose(system.M_ARO[:, 3:, 3:], si.I_S, rtol=1e-12, atol=1e-8)


@pytest.mark.parametrize("mutate, key", [
    (lambda M: M[:5, :5], "shape"),
    (lambda M: M + np.triu(np.ones((6, 6)), 1), "symmetry"),
    (lambda M: M - np.diag([0, 0, 1.0, 0, 0, 0]) * M[0, 0] * 0.5, r"\[:3, :3\]"),
    (lambda M: M - np.diag([0, 0, 0, 1, 1, 1.0]) * 1e6, "positive definite"),
])
def test_bad_mass_matrix(mutate, key):
    M = figure11_rigid_bodies()["transmitter"].rigid_mass_about_reference()
    with pytest.raises(InertiaError, match=key):
        rigid_body_from_mass_matrix(mutate(M))
