"""The solid's K, M, nodes and interface set given to Exudyn's own FEMinterface: its
Hurty/Craig–Bampton reduction (RBE2 interface) reproduces our cantilever frequencies to 1e-6
and its FFRF reduced body our rigid mass, centre of mass and inertia."""

import numpy as np
import pytest

from fem.attachment import region_from_config
from fem.body import transmitter
from fem.modal_export import as_modal_set, fe_matrices
from fem.model import build_model
from fem.modes import cantilever_modes
from brm_kernel.errors import ModalDataError
from modal_data.formats import export
from modal_data.formats.exudyn import fem_interface, read_fe_matrices
from brm_kernel.rigid_body import mass_properties

exudyn_fem = pytest.importorskip("exudyn.FEM")
N_MODES = 6
COUNTS = {"n_theta": 16, "n_r": 1, "n_z": 4}


@pytest.fixture(scope="module")
def solid():
    res = cantilever_modes(build_model(transmitter(), "solid", **COUNTS), region_from_config(kind="base"), N_MODES)
    return res, as_modal_set(res)


@pytest.fixture(scope="module")
def written(solid, tmp_path_factory):
    res, ms = solid
    (path,) = export(ms, "exudyn", tmp_path_factory.mktemp("exudyn"), fe_matrices=fe_matrices(res))
    return path


def test_file_holds_our_matrices(written, solid):
    res, _ = solid
    d = read_fe_matrices(written)
    assert (d["K"] != res.model.K).nnz == 0 and (d["M"] != res.model.M).nnz == 0
    np.testing.assert_array_equal(d["interface_nodes"], res.part.region_nodes)


def test_exudyn_hurty_craig_bampton_gives_our_frequencies_and_rigid_mass(written, solid):
    res, ms = solid
    fem = fem_interface(written)
    fem.ComputeHurtyCraigBamptonModes(boundaryNodesList=[fem.nodeSets[0]["nodeNumbers"]], nEigenModes=N_MODES,
                                      computationMode=exudyn_fem.HCBstaticModeSelection.RBE2)
    np.testing.assert_allclose(fem.GetEigenFrequenciesHz(), ms.frequencies_hz, rtol=1e-6)
    body = exudyn_fem.ObjectFFRFreducedOrderInterface(fem)
    mass, cm, inertia_cm = mass_properties(ms.M_AR)
    assert body.totalMass == pytest.approx(mass, rel=1e-9)
    np.testing.assert_allclose(body.chiU, cm + np.asarray(ms.coupling.coordinates), rtol=0, atol=1e-9)
    assert ms.coupling.coordinates == (0.0, 0.0, 0.0)  # A at the body origin: Exudyn's inertia is about A too
    np.testing.assert_allclose(body.inertiaLocal, ms.M_AR[3:, 3:], rtol=0, atol=1e-9 * np.abs(ms.M_AR).max())


def test_beam_and_missing_matrices_are_refused(tmp_path, solid):
    _, ms = solid
    with pytest.raises(ModalDataError, match="exudyn needs the FE model's K and M"):
        export(ms, "exudyn", tmp_path)
    beam_like = {**fe_matrices(solid[0]), "dofs_per_node": 6}
    with pytest.raises(ModalDataError, match="3 translational DOF per node"):
        export(ms, "exudyn", tmp_path, fe_matrices=beam_like)
