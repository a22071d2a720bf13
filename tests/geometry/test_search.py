"""The chunker end to end: the issue's required properties on the dome and the arch."""

import math

import numpy as np
import pytest

from aerial_print_env.config import Config, ExtruderConfig, FleetConfig, SearchConfig
from aerial_print_env.geometry import (
    InsufficientFleetError,
    SearchBoundError,
    builtin_mesh,
    chunk_mesh,
)
from aerial_print_env.geometry.chunker import resting_area
from aerial_print_env.geometry.contact import contacts

#: a light material, so that one UAV may carry a tank this large (the chunker reads only its volume)
FOAM = ExtruderConfig(material="pu_foam")


def _check_plan(plan, mesh):
    vols = plan.volumes_m3
    assert vols.sum() == pytest.approx(mesh.volume, rel=1e-6)
    assert plan.mesh_volume_m3 == pytest.approx(mesh.volume, rel=1e-12)
    for c in plan.chunks:
        assert c.mesh.is_watertight and c.mesh.is_winding_consistent
        assert c.mesh.volume == pytest.approx(c.volume_m3, rel=1e-9)
    for p in plan.tree.planes():
        assert math.acos(min(1.0, p.n[2])) <= plan.phi_max + 1e-9
    load = np.zeros(len(plan.capacities_m3))
    for c in plan.chunks:
        load[c.uav] += c.volume_m3
    assert np.all(load <= np.asarray(plan.capacities_m3) * (1 + 1e-9))
    order = {c.id: c.order for c in plan.chunks}
    found = contacts(plan)
    for k in found:
        assert order[k.lower] < order[k.upper], f"chunk {k.upper} printed before {k.lower} it rests on"
    assert [c.order for c in plan.chunks] == list(range(len(plan.chunks)))
    assert [leaf.chunk_id for leaf in plan.tree.leaves_in_order()] == [c.id for c in plan.chunks]
    return found


def test_dome_paper_case(dome, dome_plan):
    found = _check_plan(dome_plan, dome)
    assert len(dome_plan.chunks) == 7  # the fewest 8 x 4 L allows for 25.24 L
    assert dome_plan.cv <= 0.01
    assert dome_plan.feasible
    assert len(found) >= len(dome_plan.chunks) - 1


@pytest.mark.parametrize("which", ["dome_plan", "arch_plan"])
def test_base_planes_are_touched_cuts_of_the_path(which, request):
    plan = request.getfixturevalue(which)
    first = plan.chunks[0]
    assert first.base_plane is None and first.on_ground
    for c in plan.chunks:
        touched = [p for p, s in c.bounds if s > 0 and resting_area(c.mesh, p) > 1e-10]
        assert c.base_plane == (touched[-1] if touched else None)
        if c.base_plane is None:
            assert c.on_ground, f"chunk {c.id} rests on neither a cut nor the ground"
        for plane, side in c.bounds:
            d = plane.signed_distance(c.mesh.vertices)
            assert (d * side).min() >= -1e-6


def test_arch_splits_into_several_pieces(arch_plan):
    mesh = builtin_mesh("arch")
    _check_plan(arch_plan, mesh)
    assert len(arch_plan.chunks) >= 6


def test_same_seed_same_plan():
    cfg = Config(fleet=FleetConfig.uniform(4, 7.0), search=SearchConfig(seed=3))
    a = chunk_mesh(builtin_mesh("box"), cfg)
    b = chunk_mesh(builtin_mesh("box"), cfg)
    assert [c.volume_m3 for c in a.chunks] == [c.volume_m3 for c in b.chunks]
    assert list(a.tree.planes()) == list(b.tree.planes())
    assert [c.uav for c in a.chunks] == [c.uav for c in b.chunks]


def test_cv_mode_reproduces_the_paper_cost():
    cfg = Config(fleet=FleetConfig.uniform(4, 7.0), search=SearchConfig(cost="cv"))
    plan = chunk_mesh(builtin_mesh("box"), cfg)
    _check_plan(plan, builtin_mesh("box"))


def test_fleet_too_small_gives_both_volumes(dome):
    with pytest.raises(InsufficientFleetError, match=r"carries 20 L .* needs 25\.24 L"):
        chunk_mesh(dome, Config(fleet=FleetConfig.uniform(5, 4.0)))


def test_round_bound_names_best_tree(dome):
    cfg = Config(fleet=FleetConfig.uniform(8, 4.0), search=SearchConfig(max_rounds=2))
    with pytest.raises(SearchBoundError, match=r"max_rounds=2.*best tree found: 3 chunks after 2 cuts"):
        chunk_mesh(dome, cfg)


def test_time_bound(dome):
    cfg = Config(fleet=FleetConfig.uniform(8, 4.0), search=SearchConfig(time_limit_s=1e-3))
    with pytest.raises(SearchBoundError, match=r"time_limit_s=0\.001.*best tree found"):
        chunk_mesh(dome, cfg)


def test_one_uav_large_enough_needs_no_cut():
    plan = chunk_mesh(builtin_mesh("box"), Config(fleet=FleetConfig.uniform(1, 30.0, extruder=FOAM)))
    assert len(plan.chunks) == 1 and plan.chunks[0].base_plane is None
    assert plan.tree.is_leaf


def test_material_factor_counts(dome):
    cfg = Config(fleet=FleetConfig.uniform(8, 4.0), search=SearchConfig(material_factor=1.5))
    with pytest.raises(InsufficientFleetError, match="material_factor 1.5"):
        chunk_mesh(dome, cfg)


def test_seed_override(dome):
    cfg = Config(fleet=FleetConfig.uniform(4, 7.0))
    plan = chunk_mesh(builtin_mesh("box"), cfg, seed=5)
    assert plan.seed == 5


def test_chunk_size_bound_keeps_cutting(dome):
    """search.max_chunk_volume_l = 2: the dome becomes 13 chunks of at most 2 L, two to a 4 L tank."""
    cfg = Config(fleet=FleetConfig.uniform(8, 4.0), search=SearchConfig(max_chunk_volume_l=2.0))
    plan = chunk_mesh(dome, cfg)
    _check_plan(plan, dome)
    assert len(plan.chunks) == 13
    assert max(plan.volumes_m3) <= 2e-3 * (1 + 1e-9)
    assert np.bincount([c.uav for c in plan.chunks]).max() >= 2  # a UAV prints several chunks


def test_chunk_size_bound_is_validated():
    from aerial_print_env.config import ConfigError, load_config

    with pytest.raises(ConfigError, match="'search.max_chunk_volume_l' must be >= 0.0, got -1.0"):
        load_config(overrides={"search": {"max_chunk_volume_l": -1.0}})
    assert SearchConfig().max_chunk_material_m3 is None
    assert SearchConfig(max_chunk_volume_l=2.5).max_chunk_material_m3 == pytest.approx(2.5e-3)


def test_evaluation_bound_names_best_tree(dome):
    """The default bound is a count of cuts, so the same search fails the same way on any machine."""
    cfg = Config(fleet=FleetConfig.uniform(8, 4.0), search=SearchConfig(max_evaluations=3))
    with pytest.raises(SearchBoundError, match=r"max_evaluations=3.*best tree found"):
        chunk_mesh(dome, cfg)


def test_no_time_bound_by_default():
    assert SearchConfig().time_limit_s == 0.0
    assert SearchConfig().max_evaluations > 0


@pytest.mark.parametrize(
    "override, pattern",
    [
        ({"max_evaluations": 0}, r"search\.max_evaluations' must be >= 1, got 0"),
        ({"time_limit_s": -1.0}, r"search\.time_limit_s' must be >= 0\.0, got -1\.0"),
        ({"extra_chunk_counts": -1}, r"search\.extra_chunk_counts' must be >= 0, got -1"),
        ({"count_cv_goal": -0.1}, r"search\.count_cv_goal' must be >= 0\.0"),
        ({"cost": "papers"}, r"search\.cost' must be one of \['lookahead', 'cv', 'paper'\]"),
        ({"max_evaluations": 1.5}, r"search\.max_evaluations' must be an integer"),
    ],
)
def test_search_keys_are_validated(override, pattern):
    from aerial_print_env.config import ConfigError, load_config

    with pytest.raises(ConfigError, match=pattern):
        load_config(overrides={"search": override})


def test_search_config_is_validated_on_construction():
    from aerial_print_env.config import ConfigError

    with pytest.raises(ConfigError, match=r"search\.n_normals' must be >= 1, got 0"):
        SearchConfig(n_normals=0)


def test_every_search_key_is_documented():
    import dataclasses

    missing = [f.name for f in dataclasses.fields(SearchConfig) if not f.metadata.get("doc")]
    assert not missing, f"undocumented search keys: {missing}"


def test_chunk_counts_are_those_the_tanks_allow():
    from aerial_print_env.geometry.search import chunk_counts

    # 64 L in 9 x 8 L: 8 and 9 equal chunks fit one to a tank, 10 to 15 do not fit, 16 fit two to a tank
    assert chunk_counts(64e-3, (8e-3,) * 9, 8, 2) == (8, 9, 16)
    assert chunk_counts(64e-3, (8e-3,) * 12, 8, 2) == (8, 9, 10)
    assert chunk_counts(64e-3, (8e-3,) * 12, 8, 0) == (8,)
    assert chunk_counts(64e-3, (8e-3,) * 9, 13, 2, max_chunk=5e-3) == (13, 16, 17)  # 14, 15: over 4 L, one a tank


def test_a_later_chunk_count_wins_when_k_leaves_unequal_chunks():
    """64 L room with a door and windows in 12 x 8 L tanks: aiming at 8 chunks leaves 9 unequal ones
    (CV 0.18); the search moves on to 9 equal chunks (with balancing off), and balancing alone evens
    out the 9 chunks found aiming at 8."""
    from aerial_print_env.geometry.procedural import procedural_mesh

    mesh = procedural_mesh("room", 64e-3)
    fleet = FleetConfig.uniform(12, 8.0)
    plan = chunk_mesh(mesh, Config(fleet=fleet))
    _check_plan(plan, mesh)
    assert len(plan.chunks) == 9 and plan.cv <= 1e-3
    counts = chunk_mesh(mesh, Config(fleet=fleet, search=SearchConfig(balance_iterations=0)))
    _check_plan(counts, mesh)
    assert len(counts.chunks) == 9 and counts.cv <= 1e-3
    balanced = chunk_mesh(mesh, Config(fleet=fleet, search=SearchConfig(extra_chunk_counts=0)))
    _check_plan(balanced, mesh)
    assert len(balanced.chunks) == 9 and balanced.cv <= 1e-3
    only_k = chunk_mesh(mesh, Config(fleet=fleet, search=SearchConfig(extra_chunk_counts=0, balance_iterations=0)))
    assert only_k.cv > 0.1  # the old behaviour, for contrast


def test_paper_search_runs_as_written():
    """search.cost: paper on the box: a valid plan, scored by plain CV."""
    box = builtin_mesh("box")
    plan = chunk_mesh(box, Config(fleet=FleetConfig.uniform(4, 7.0), search=SearchConfig(cost="paper")))
    _check_plan(plan, box)
    assert plan.cost == pytest.approx(plan.cv, abs=1e-12)
