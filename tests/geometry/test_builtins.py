import numpy as np
import pytest

from aerial_print_env.geometry.builtins import BUILTINS, DOME_VOLUME_M3, builtin_mesh
from aerial_print_env.geometry.cut import cut_mesh
from aerial_print_env.geometry.plan import Plane


@pytest.mark.parametrize("name", sorted(BUILTINS))
def test_builtin_is_closed_and_on_ground(name):
    m = builtin_mesh(name)
    assert m.is_watertight and m.is_winding_consistent
    assert m.volume > 0
    assert m.bounds[0][2] == pytest.approx(0.0, abs=1e-12)


def test_dome_matches_paper():
    m = builtin_mesh("dome")
    assert m.volume == pytest.approx(DOME_VOLUME_M3, rel=5e-3)
    assert 7000 <= len(m.faces) <= 9000
    assert np.linalg.norm(m.vertices, axis=1).max() == pytest.approx(0.30, rel=1e-7)


def test_shelter_is_large():
    m = builtin_mesh("shelter")
    assert m.extents[0] == pytest.approx(3.0, rel=1e-3)
    assert 0.1 < m.volume < 1.0


def test_arch_cut_leaves_two_legs():
    res = cut_mesh(builtin_mesh("arch"), Plane((0.0, 0.0, 1.0), (0.0, 0.0, 0.1)))
    assert len(res.negative) == 2 and len(res.positive) == 1


def test_unknown_builtin():
    with pytest.raises(ValueError, match="unknown built-in mesh 'sphere'"):
        builtin_mesh("sphere")


def test_bridge_overhangs_for_planar_layers_but_not_along_the_auto_directions():
    """The bridge's soffits lean 60 deg out: horizontal layers leave them unsupported, the auto mode's
    per-chunk directions (tilted towards the span's centre) do not, once the configured fleet's chunker has cut it."""
    import math

    from aerial_print_env.config import SlicerConfig, load_config
    from aerial_print_env.geometry import chunk_mesh
    from aerial_print_env.geometry.builtins import BRIDGE_HALF_SPAN, BRIDGE_SOFFIT_RISE_DEG, BRIDGE_WIDTH
    from aerial_print_env.geometry.overhang import plan_builds, unsupported_overhang_area

    mesh = builtin_mesh("bridge")
    assert mesh.is_watertight and mesh.volume == pytest.approx(19.77e-3, rel=1e-3)
    soffits = 2 * BRIDGE_HALF_SPAN / math.cos(math.radians(BRIDGE_SOFFIT_RISE_DEG)) * BRIDGE_WIDTH
    from aerial_print_env.geometry.plan import Chunk

    whole = Chunk(id=0, mesh=mesh, volume_m3=float(mesh.volume), order=0)
    assert unsupported_overhang_area(whole) == pytest.approx(soffits, rel=1e-9)

    config = load_config("bridge")
    assert config.mesh == "bridge" and config.slicer.mode == "auto"
    assert config.fleet.total_capacity_m3 >= mesh.volume
    plan = chunk_mesh(mesh, config)
    assert len(plan.chunks) >= 2
    planar = sum(b.chosen.overhang_m2 for b in plan_builds(plan, SlicerConfig(mode="planar")).values())
    auto = sum(b.chosen.overhang_m2 for b in plan_builds(plan, config.slicer).values())
    assert planar == pytest.approx(soffits, rel=1e-6)  # the cuts leave every soffit face in some chunk
    assert auto < 0.1 * planar


def test_ring_is_four_arcs_gateways_wider_than_the_separation():
    """The concurrent print's ring: four separate arcs of the stated size whose gateways (the gaps
    between their footprints) are wider than the ring config's separation D, with room for an
    airframe a few centimetres larger."""
    import math

    from aerial_print_env.config import load_config
    from aerial_print_env.geometry import builtins as b
    from aerial_print_env.geometry.separation import footprint, footprint_distances, separation

    m = builtin_mesh("ring")
    arcs = m.split(only_watertight=True)
    assert len(arcs) == b.RING_GATES
    gate = 2 * math.asin(b.RING_GATE_WIDTH / (2 * b.RING_RADIUS))
    arc = 2 * math.pi / b.RING_GATES - gate
    annulus = math.pi * ((b.RING_RADIUS + b.RING_THICKNESS / 2) ** 2 - (b.RING_RADIUS - b.RING_THICKNESS / 2) ** 2)
    exact = annulus * b.RING_HEIGHT * arc * b.RING_GATES / (2 * math.pi)
    assert m.volume == pytest.approx(exact, rel=1e-3)  # the facets' chord sag only
    assert 20e-3 < m.volume < 32e-3  # within the 8 x 4 L fleet's tanks
    assert m.extents[2] == pytest.approx(b.RING_HEIGHT)
    assert m.extents[0] == pytest.approx(2 * b.RING_RADIUS + b.RING_THICKNESS, rel=1e-3)
    config = load_config("ring")
    assert config.mesh == "ring"
    d = separation(config.fleet, config.search.phi_max(config.fleet.extruder.phi_extr),
                   config.schedule.max_body_tilt_deg).distance
    gaps = footprint_distances([footprint(a) for a in arcs])
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() > d + 0.2  # the gateways: every pair of arcs is D apart, with 20 cm to spare
    assert gaps.min() == pytest.approx(2 * (b.RING_RADIUS - b.RING_THICKNESS / 2) * math.sin(gate / 2), rel=1e-2)
