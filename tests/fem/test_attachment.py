"""Attachment regions: a side patch given in m and deg is the patch computed (mesh breaks), the
elastic patch's springs (exact area, continuity in the edges, the clamp as k → ∞) and its
Eq 11–13 blocks (constraint modes = rigid-body motions)."""

import numpy as np
import pytest

from fem.attachment import ElasticPatch, SidePatch, partition, patch_breaks, region_extent, wall_springs
from fem.body import preset
from fem.mesh.base import edge_positions
from fem.model import assemble_model, build_mesh, build_model, rigid_body_field
from fem.modes import cantilever_modes


@pytest.fixture(scope="module")
def body():
    return preset("transmitter")


def test_edge_positions_put_each_break_on_an_edge_and_keep_the_count():
    e = edge_positions(4.0, 6, [1.5, 2.5])
    assert {1.5, 2.5} <= set(e) and e[0] == 0.0 and e[-1] == 4.0 and e.size == 7  # each break moved one edge
    assert np.all(np.diff(e) >= 0.5 * 4.0 / 6 - 1e-12)
    t = edge_positions(360.0, 16, [-10.0, 10.0], periodic=True)
    # both breaks lie within half an interval of 0°, which they replace together: one element more
    assert {350.0, 10.0} <= set(t) and 0.0 not in set(t) and t.size == 18 and t[-1] == t[0] + 360.0


@pytest.mark.parametrize("family", ["solid", "shell"])
def test_patch_in_metres_and_degrees_selects_the_same_region_on_two_levels(body, family):
    """Without breaks the coarse mesh shrinks a 1 m patch to its node grid; with the patch's edges
    as rings and meridians every level selects exactly the patch (extent to round-off, far below
    one element edge)."""
    patch = SidePatch(z_centre=2.0, z_length=1.0, angular_width_deg=90.0)
    if family == "solid":  # its coarse node rings are 1/3 m apart: the 0.67 m
        plain = build_mesh(body, family, "coarse")
        shrunk = region_extent(plain, patch.select(plain))
        assert shrunk["z_max_m"] - shrunk["z_min_m"] == pytest.approx(2 / 3)
    extents = []
    for level in ("coarse", "default"):
        mesh = build_mesh(body, family, level, **patch_breaks(patch))
        ext = region_extent(mesh, patch.select(mesh))
        assert ext["z_min_m"] == pytest.approx(1.5, abs=1e-12) and ext["z_max_m"] == pytest.approx(2.5, abs=1e-12)
        assert ext["angle_min_deg"] == pytest.approx(-45.0, abs=1e-9)
        assert ext["angle_max_deg"] == pytest.approx(45.0, abs=1e-9)
        extents.append(ext)
    assert extents[1]["n_nodes"] > extents[0]["n_nodes"]  # finer mesh, same region
    spans = [(e["z_max_m"] - e["z_min_m"], e["angle_max_deg"] - e["angle_min_deg"]) for e in extents]
    edge = (body.length / 12, 360.0 / 32)  # the finer level's smallest uniform element edge (solid default)
    assert abs(spans[1][0] - spans[0][0]) < 1e-9 * edge[0] and abs(spans[1][1] - spans[0][1]) < 1e-9 * edge[1]


def test_breaks_leave_an_unbroken_mesh_bit_identical(body):
    for family in ("beam", "shell", "solid"):
        a = build_mesh(body, family, "coarse")
        b = build_mesh(body, family, "coarse", z_breaks=[], theta_breaks_deg=[])
        assert np.array_equal(a.points, b.points) and np.array_equal(a.cells, b.cells)


@pytest.mark.parametrize("family", ["solid", "shell"])
def test_wall_springs_integrate_the_patch_area_exactly(body, family):
    """Σ over one translation's K_s entries = k × area of the rectangle on the wall's cylinder (Σ N = 1),
    for a patch cutting faces at arbitrary positions and crossing θ = ±180°."""
    model = build_model(body, family, "coarse")
    radius = body.ro if family == "solid" else body.mid_radius
    tx = np.arange(0, model.n_dof, model.dofs_per_node)
    for patch, area in ((SidePatch(2.0, 4.0, 360.0), 2 * np.pi * radius * 4.0),
                        (SidePatch(1.31, 0.77, 73.0, azimuth_deg=170.0), np.radians(73.0) * radius * 0.77),
                        (SidePatch(3.9, 1.0, 20.0), np.radians(20.0) * radius * 0.6)):  # clipped at z = L
        k_s = wall_springs(model, ElasticPatch(patch, 2.5))
        assert k_s[tx][:, tx].sum() == pytest.approx(2.5 * area, rel=1e-12)
        assert abs(k_s - k_s.T).max() == 0.0


def test_wall_springs_are_continuous_in_the_patch_edges(body):
    model = build_model(body, "solid", "coarse")
    k = [wall_springs(model, ElasticPatch(SidePatch(2.0, 1.0 + d, 90.0 + 100 * d), 1e6)) for d in (0.0, 1e-7)]
    assert abs(k[1] - k[0]).max() < 1e-5 * abs(k[0]).max()


def test_wall_springs_geometry_is_per_model_and_dropped_with_it(body):
    """The patch-independent wall geometry is computed once per model: a second model (the mesh
    with breaks on the patch's edges, same node count) gets its own, and a model's entry goes
    when the model does."""
    import gc

    from fem import attachment

    patch = ElasticPatch(SidePatch(1.31, 0.77, 73.0), 2.5)
    coarse = build_model(body, "solid", "coarse")
    broken = assemble_model(body, build_mesh(body, "solid", "coarse", **patch_breaks(patch.patch)), "solid")
    first = wall_springs(coarse, patch)
    assert abs(wall_springs(broken, patch) - first).max() > 1e-3 * abs(first).max()  # the edges moved
    assert abs(wall_springs(coarse, patch) - first).max() == 0.0
    area = np.radians(73.0) * body.ro * 0.77
    for k_s in (first, wall_springs(broken, patch)):  # Σ N = 1: each mesh's faces integrate the rectangle's area
        tx = np.arange(0, coarse.n_dof, coarse.dofs_per_node)
        assert k_s[tx][:, tx].sum() == pytest.approx(2.5 * area, rel=1e-12)
    key = id(broken)
    assert key in attachment._WALLS
    del broken
    gc.collect()
    assert key not in attachment._WALLS


def test_elastic_patch_constraint_modes_are_rigid_and_tend_to_the_clamp(body):
    """Φ_R = −K_II⁻¹ K_IA is the rigid-body field G of every node (K G = 0), so M_AR = Gᵀ M G, the
    mesh's whole rigid mass about A; with k → ∞ the frequencies approach the clamp of the same (mesh-resolved) patch."""
    patch = SidePatch(2.0, 1.0, 90.0)
    mesh = build_mesh(body, "solid", "coarse", **patch_breaks(patch))
    model = assemble_model(body, mesh, "solid", "coarse")
    stiff = cantilever_modes(model, ElasticPatch(patch, 1e13), 6)
    clamp = cantilever_modes(model, patch, 6)
    np.testing.assert_allclose(stiff.frequencies_hz, clamp.frequencies_hz, rtol=2e-4)
    soft = cantilever_modes(model, ElasticPatch(patch, 1e8), 6)
    assert np.all(soft.frequencies_hz < clamp.frequencies_hz)
    g = rigid_body_field(mesh.points, model.dofs_per_node, (0.0, 0.0, 0.0))
    part = partition(model, ElasticPatch(patch, 1e8))
    k_ii_g = part.K_II @ g  # = −K_IA: the identity behind Φ_R = G (K G = 0)
    np.testing.assert_allclose(k_ii_g, -part.K_IA, rtol=0, atol=1e-9 * np.abs(part.K_IA).max())
    np.testing.assert_array_equal(soft.phi_R, g)
    np.testing.assert_allclose(soft.M_AR, g.T @ (model.M @ g), rtol=1e-9, atol=1e-9 * body.mass)
    np.testing.assert_allclose(soft.M_AR[0, 0], body.mass, rtol=1e-4)  # the coarse mesh's mass
    assert part.interior.size == model.n_dof and part.region_nodes.size == 0


def test_elastic_patch_needs_a_wall(body):
    from fem.errors import FEInputError
    with pytest.raises(FEInputError, match="elastic"):
        wall_springs(build_model(body, "beam", "coarse"), ElasticPatch(SidePatch(2.0, 1.0, 90.0), 1e6))
    with pytest.raises(FEInputError, match="covers no wall"):
        wall_springs(build_model(body, "shell", "coarse"), ElasticPatch(SidePatch(9.0, 1.0, 90.0), 1e6))
    with pytest.raises(FEInputError, match="stiffness"):
        ElasticPatch(SidePatch(2.0, 1.0, 90.0), -1.0)
