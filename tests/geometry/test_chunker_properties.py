"""The chunker on shapes it has not seen: procedurally built non-convex closed solids with openings
(rooms with a door and windows, L- and U-shapes, rings with a doorway), at fleets from tight to
generous, with the default search.

Properties of every plan: each chunk is a closed solid, the chunks' volumes add up to the mesh's,
and the chunks fit the tanks. With at least one tank to spare the chunks are equal (CV <= 0.01):
when the mesh nearly fills the fewest tanks K, the search must move on to K + 1 equal chunks rather
than leave an unequal (K + 1)-th piece. The explicit examples are cases the search once got wrong
(a 64 L room or U for 12 x 8 L tanks ended as 9 chunks with CV 0.18 and 0.14).

Runtime: about 60 examples of a few hundred triangles each, some 20-40 s on one core.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from aerial_print_env.config import Config, FleetConfig
from aerial_print_env.geometry import SearchBoundError, chunk_mesh
from aerial_print_env.geometry.cost import fewest_equal_chunks
from aerial_print_env.geometry.procedural import SHAPES, procedural_mesh

LITRE = 1e-3


def _check_plan(plan, mesh, capacities_m3) -> None:
    vols = plan.volumes_m3
    assert vols.sum() == pytest.approx(mesh.volume, rel=1e-6)
    for c in plan.chunks:
        assert c.mesh.is_watertight and c.mesh.is_winding_consistent, f"chunk {c.id} is not closed"
        assert c.mesh.volume == pytest.approx(c.volume_m3, rel=1e-9)
    load = np.zeros(len(capacities_m3))
    for c in plan.chunks:
        load[c.uav] += c.volume_m3
    assert np.all(load <= np.asarray(capacities_m3) * (1 + 1e-9)), "a UAV's chunks exceed its tank"


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    shape=st.sampled_from(SHAPES),
    a=st.floats(0.0, 1.0),
    b=st.floats(0.0, 1.0),
    k=st.integers(2, 9),
    fill=st.sampled_from([0.9, 0.97, 0.99, 0.995, 0.999, 1.0, 1.0]),
    spare=st.sampled_from([0, 1, 2, 4]),
    litres=st.sampled_from([4.0, 8.0]),
)
@example(shape="room", a=0.5, b=0.5, k=8, fill=1.0, spare=4, litres=8.0)  # 64 L, 12 x 8 L: CV 0.18 before
@example(shape="u_shape", a=0.1, b=0.9, k=8, fill=1.0, spare=4, litres=8.0)  # CV 0.14 before
@example(shape="ring", a=0.8, b=0.8, k=8, fill=0.995, spare=1, litres=8.0)  # 63.7 L in 9 x 8 L: CV 0.23 before
@example(shape="u_shape", a=0.2, b=0.5, k=4, fill=1.0, spare=1, litres=8.0)  # 32 L in 5 x 8 L: CV 0.13 before
def test_chunks_are_closed_fit_and_equal_with_a_tank_to_spare(shape, a, b, k, fill, spare, litres):
    """The mesh fills ``fill`` of ``k`` tanks of ``litres``; the fleet has ``spare`` tanks more."""
    mesh = procedural_mesh(shape, fill * k * litres * LITRE, a, b)
    assert mesh.is_watertight
    fleet = FleetConfig.uniform(k + spare, litres)
    assert fewest_equal_chunks(mesh.volume, fleet.capacities_m3) == k
    try:
        plan = chunk_mesh(mesh, Config(fleet=fleet))
    except SearchBoundError:
        # without a spare tank, K chunks of exactly one tank each may be out of the search's reach
        assert spare == 0
        return
    _check_plan(plan, mesh, fleet.capacities_m3)
    if spare >= 1:
        assert plan.cv <= 0.01, f"{len(plan.chunks)} chunks of {np.round(plan.volumes_m3 / LITRE, 3)} L"


def test_ring_filling_eight_of_nine_tanks():
    """A 64 L ring with a doorway in 9 x 8 L tanks: aiming at K = 8 the search ends with 9 chunks of
    7.0-7.2 L (CV 0.012), and aiming at 9 or 16 a cut leaves a side in two unequal pieces (CV 0.22,
    0.28); sliding each cut along its normal (the balancing pass) evens the 9 chunks out."""
    mesh = procedural_mesh("ring", 64 * LITRE, 0.5, 0.8)
    fleet = FleetConfig.uniform(9, 8.0)
    plan = chunk_mesh(mesh, Config(fleet=fleet))
    _check_plan(plan, mesh, fleet.capacities_m3)
    assert len(plan.chunks) == 9
    assert plan.cv <= 0.01


def test_balancing_is_what_evens_the_ring_out():
    """Without the balancing pass the same ring stays unequal (the pass is what the test above needs)."""
    mesh = procedural_mesh("ring", 64 * LITRE, 0.5, 0.8)
    config = Config(fleet=FleetConfig.uniform(9, 8.0))
    plan = chunk_mesh(mesh, replace(config, search=replace(config.search, balance_iterations=0)))
    assert plan.cv > 0.01
