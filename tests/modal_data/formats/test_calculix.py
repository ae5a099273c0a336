"""CalculiX cross-check of the hex20 solid: our base-clamped modes and CalculiX's C3D20 modes on
the same mesh (deck written by modal_data.formats.calculix), frequencies and participation factors to
1e-5; and the difference between CalculiX's factors and the Eq 13 coupling M_AE."""

import os

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from fem.body import transmitter
from fem.calculix_check import ccx_available, pair_invariants, run_ccx
from fem.model import build_model, rigid_body_field
from modal_data import ModalSet, ModeShapes, degenerate_groups
from modal_data.formats.calculix import read_calculix_dat, write_calculix_deck
from brm_kernel.errors import ModalDataError

N_MODES = 10
COUNTS = {"n_theta": 16, "n_r": 1, "n_z": 4}
needs_ccx = pytest.mark.skipif(not ccx_available(), reason="CalculiX ccx not on PATH")


def invariants(freqs, factors):
    """Per degenerate group and direction √(Σ factor²): independent of the basis chosen inside
    a degenerate pair and of mode signs."""
    return pair_invariants(degenerate_groups(freqs), factors)


def assert_close_by_column(actual, desired, rtol, floor):
    """|actual − desired| ≤ rtol·|desired| + floor·(column maximum of |desired|)."""
    tol = rtol * np.abs(desired) + floor * np.abs(desired).max(axis=0)
    bad = np.abs(actual - desired) > tol
    assert not bad.any(), f"mismatch at {np.argwhere(bad).tolist()}:\n{actual}\n{desired}"


@pytest.fixture(scope="module")
def ours():
    """Base-clamped transmitter modes by our hex20 element: z = 0 nodes fixed (DOF 1–3)."""
    body = transmitter()
    model = build_model(body, "solid", **COUNTS)
    p = model.mesh.points
    fixed_nodes = np.flatnonzero(p[:, 2] == 0.0)
    fixed = (fixed_nodes[:, None] * 3 + np.arange(3)).ravel()
    free = np.setdiff1d(np.arange(model.n_dof), fixed)
    k_ii, m_ii = model.K[free][:, free].tocsc(), model.M[free][:, free].tocsc()
    lam, phi = spla.eigsh(k_ii, k=N_MODES, M=m_ii, sigma=0.0)
    order = np.argsort(lam)
    lam, phi = lam[order], phi[:, order]
    phi /= np.sqrt(np.einsum("ik,ik->k", phi, m_ii @ phi))
    g = rigid_body_field(p, 3, (0.0, 0.0, 0.0))  # about A = the global origin
    m_ia = model.M[free][:, fixed] @ g[fixed]  # interior–attachment mass coupling (RBE2 at A)
    ccx_way = phi.T @ (m_ii @ g[free])  # Φ_Eᵀ M_II Φ_R: free DOF only
    return {"body": body, "model": model, "fixed_nodes": fixed_nodes, "free": free, "phi": phi,
            "freq": np.sqrt(lam) / (2 * np.pi), "ccx_way": ccx_way, "interface": phi.T @ m_ia}


@pytest.fixture(scope="module")
def calculix(ours, tmp_path_factory):
    """Deck from a minimal ModalSet through export_calculix, run by ccx, .dat read back (run_ccx)."""
    body, model = ours["body"], ours["model"]
    n_nodes = model.mesh.n_nodes
    phi_nodes = np.zeros((N_MODES, model.n_dof))
    phi_nodes[:, ours["free"]] = ours["phi"].T
    modal_set = ModalSet(
        name="transmitter.solid", body="transmitter", model="solid", source="fem",
        frequencies_hz=ours["freq"], generalized_mass=np.ones(N_MODES),
        generalized_stiffness=(2 * np.pi * ours["freq"]) ** 2,
        M_AE=ours["ccx_way"] + ours["interface"], M_AR=None, mode_types=("",) * N_MODES,
        material={k: getattr(body, k) for k in ("youngs_modulus", "poisson_ratio", "density")},
        attachment={"region_nodes": ours["fixed_nodes"].tolist()},
        shapes=ModeShapes(model.mesh.points, model.mesh.cells, "hexahedron20",
                          phi_nodes.reshape(N_MODES, n_nodes, 3), np.zeros((6, n_nodes, 3))))
    return run_ccx(modal_set, tmp_path_factory.mktemp("ccx"), N_MODES, timeout=300)


@needs_ccx
def test_frequencies_match_calculix(ours, calculix):
    np.testing.assert_allclose(ours["freq"], calculix.frequencies_hz, rtol=1e-5)
    np.testing.assert_allclose(calculix.omega_rad_s**2, calculix.eigenvalues, rtol=1e-6)


@needs_ccx
def test_participation_factors_match_calculix(ours, calculix):
    mine = invariants(ours["freq"], ours["ccx_way"])
    theirs = invariants(ours["freq"], calculix.participation)
    assert_close_by_column(mine, theirs, 1e-5, 1e-5)
    if calculix.effective_mass is not None:  # CalculiX prints the squares as effective mass
        assert_close_by_column(calculix.effective_mass, calculix.participation**2, 1e-5, 1e-9)


@needs_ccx
def test_calculix_factor_versus_eq13_coupling(ours, calculix):
    """CalculiX omits the fixed nodes' mass: its factor is Φ_Eᵀ M_II Φ_R, while Eq 13 adds the
    interface term Φ_Eᵀ M_IA (about A = the global origin here)."""
    freq = ours["freq"]
    m_ae = ours["ccx_way"] + ours["interface"]
    inv_ccx = invariants(freq, calculix.participation)
    inv_mae = invariants(freq, m_ae)
    inv_int = invariants(freq, ours["interface"])
    print("\ngroup  f (Hz)    sqrt(sum sq) per direction tx ty tz rx ry rz: CalculiX | M_AE | interface")
    for g, a, b, c in zip(degenerate_groups(freq), inv_ccx, inv_mae, inv_int):
        print(f"{g}  {freq[g[0]]:9.5f}  " + " ".join(f"{x:9.4g}" for x in a) + " | "
              + " ".join(f"{x:9.4g}" for x in b) + " | " + " ".join(f"{x:9.4g}" for x in c))
    # the interface term is small but not negligible: some % of the coupled factors
    coupled = inv_mae > 1e-6 * inv_mae.max(axis=0)
    rel = inv_int[coupled] / inv_mae[coupled]
    print(f"|Φ_Eᵀ M_IA| / |M_AE| over coupled entries: {rel.min():.3e} .. {rel.max():.3e}")
    assert 1e-4 < rel.max() < 0.5


@needs_ccx
def test_pipeline_cantilever_modes_agree(ours, calculix):
    """The production path (fem.modes, RBE2 at A by constraint elimination) gives CalculiX's
    frequencies and the same Eq 13 coupling as the direct computation above."""
    modes = pytest.importorskip("fem.modes")
    cm = modes.cantilever_modes(ours["model"], n_modes=N_MODES, point=(0.0, 0.0, 0.0))
    np.testing.assert_allclose(cm.frequencies_hz, calculix.frequencies_hz, rtol=1e-5)
    mine = invariants(ours["freq"], ours["ccx_way"] + ours["interface"])
    theirs = invariants(ours["freq"], cm.M_AE)
    assert_close_by_column(theirs, mine, 1e-6, 1e-9)


def test_deck_layout_and_bad_input(tmp_path):
    body = transmitter()
    mesh = build_model(body, "solid", n_theta=3, n_r=1, n_z=1).mesh
    mat = {"youngs_modulus": 1e8, "poisson_ratio": 0.3, "density": 233.23}
    base = np.flatnonzero(mesh.points[:, 2] == 0.0)
    path = tmp_path / "d.inp"
    write_calculix_deck(path, mesh.points, mesh.cells, mat, base, 4)
    text = path.read_text()
    assert "*ELEMENT, TYPE=C3D20" in text and "*FREQUENCY\n4\n" in text and "FIXED, 1, 3" in text
    # first element: 1-based ids, 15 nodes then a continuation line with the last 5
    lines = text.splitlines()
    i = lines.index("*ELEMENT, TYPE=C3D20, ELSET=EALL")
    assert [int(v) for v in (lines[i + 1] + lines[i + 2]).replace(",", " ").split()] == [1, *(mesh.cells[0] + 1)]
    assert all(len(field.strip()) <= 20 for ln in lines if ln[:1].isdigit() for field in ln.split(","))
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]  # no temporary left (brm_kernel.atomic)
    with pytest.raises(ModalDataError, match="fixed_nodes"):
        write_calculix_deck(path, mesh.points, mesh.cells, mat, [], 4)
    with pytest.raises(ModalDataError, match="n_modes"):
        write_calculix_deck(path, mesh.points, mesh.cells, mat, base, 0)
    with pytest.raises(ModalDataError, match="density"):
        write_calculix_deck(path, mesh.points, mesh.cells, {"youngs_modulus": 1e8, "poisson_ratio": 0.3}, base, 4)
    with pytest.raises(ModalDataError, match="EIGENVALUE"):
        read_calculix_dat(path)  # an .inp, not a .dat


@needs_ccx
def test_production_cross_check_function():
    """fem.calculix_check (used by the pipeline report) on the production path."""
    from fem.calculix_check import calculix_cross_check
    from fem.modal_export import as_modal_set
    from fem.modes import cantilever_modes

    res = cantilever_modes(build_model(transmitter(), "solid", **COUNTS), n_modes=6)
    df = calculix_cross_check(res, as_modal_set(res))
    assert df.attrs["max_freq_rel_diff"] < 1e-5
    assert df.attrs["max_participation_rel_diff"] < 1e-5
    assert 1e-5 < df.attrs["interface_over_M_AE_max"] < 0.1
    assert 0.0 < df.attrs["region_mass_fraction"] < 0.1
