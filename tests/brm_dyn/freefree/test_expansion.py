"""brm_dyn.freefree.expansion: a free-free root of the synthesis (Eq 24–25) expanded onto each body's
mesh by Eq 12, 15–18, against the same root mapped by fem.assembled as Ψ x (each body's Φ_E
embedded and turned, plus the six rigid motions about B* of the assembled model; an
independent construction: no T, no Φ_R), on the tiny hex20 meshes of test_truth.
"""

import numpy as np
import pytest

from brm_dyn.errors import FreeFreeInputError
from brm_dyn.freefree.expansion import expand_modes
from brm_dyn.freefree.fe_case import fe_free_free
from brm_dyn.spacecraft.layout import BODIES, load_layout
from brm.studies.truth import placements
from fem.assembled import assemble_bodies
from fem.body import receiver, transmitter
from fem.modal_export import as_modal_set
from fem.model import build_model
from fem.modes import cantilever_modes

COUNTS = {"n_theta": 6, "n_r": 1, "n_z": 2}
N_MODES = 12


@pytest.fixture(scope="module")
def tiny():
    models = {"transmitter": build_model(transmitter(), "solid", **COUNTS),
              "receiver": build_model(receiver(), "solid", **COUNTS)}
    res = {b: cantilever_modes(m, n_modes=N_MODES, dense=True) for b, m in models.items()}
    return models, res, {b: as_modal_set(r, checks={}) for b, r in res.items()}, load_layout()


@pytest.mark.parametrize("alpha_deg", [0.0, 60.0, 135.0])
def test_expansion_equals_the_assembled_models_psi_x(tiny, alpha_deg):
    models, res, sets, layout = tiny
    a = np.radians(alpha_deg)
    x = fe_free_free(sets, layout, [a]).modes[0]  # (N, N_e)
    am = assemble_bodies(placements(layout, models, a))
    psi = np.hstack([am.embed(i, res[b].phi_E) for i, b in enumerate(BODIES)] + [am.rigid_modes()])
    fields = {b: am.body_field(i, psi @ x) for i, b in enumerate(BODIES)}  # (N_e, n_nodes, 3)
    motion = expand_modes(x[None, :, :8], layout, [a], {b: N_MODES for b in BODIES})
    for i, b in enumerate(BODIES):
        s = sets[b].shapes
        u = motion[b].displacement(s.phi_E, s.phi_R)[0]
        np.testing.assert_allclose(u, fields[b][:8], atol=1e-9 * np.abs(fields[b][:8]).max())
        pos, _ = motion[b].in_spacecraft_frame(0, s.points, u)
        np.testing.assert_allclose(pos, am.placements[i].to_global(s.points), atol=1e-12)


def test_body_field_returns_what_embed_put_in(tiny):
    models, res, _, layout = tiny
    am = assemble_bodies(placements(layout, models, 0.4))
    for i, b in enumerate(BODIES):
        v = res[b].phi_E[:, :3]
        field = am.body_field(i, am.embed(i, v))
        interior = res[b].part.interior
        np.testing.assert_allclose(field.reshape(3, -1)[:, interior], v.T, atol=1e-14)
        assert np.all(field.reshape(3, -1)[:, res[b].part.region_dofs] == 0.0)  # reference DOF at rest


def test_wrong_length_names_the_field(tiny):
    _, _, _, layout = tiny
    with pytest.raises(FreeFreeInputError, match="modes"):
        expand_modes(np.zeros((1, 5, 2)), layout, [0.0], {b: N_MODES for b in BODIES})
