import pytest

from aerial_print_env.config import Config, ExtruderConfig, FleetConfig
from aerial_print_env.geometry import builtin_mesh, chunk_mesh
from aerial_print_env.geometry.chunker import resting_area
from aerial_print_env.geometry.contact import contacts


def test_halved_box_rests_on_its_lower_half():
    foam = ExtruderConfig(material="pu_foam")  # two 12.5 L tanks a UAV can lift
    plan = chunk_mesh(builtin_mesh("box"), Config(fleet=FleetConfig.uniform(2, 12.5, extruder=foam)))
    assert len(plan.chunks) == 2
    lower, upper = plan.chunks
    found = contacts(plan)
    assert [(c.lower, c.upper) for c in found] == [(lower.id, upper.id)]
    # The smallest cut halving the 0.40 x 0.30 x 0.20 m box is not the horizontal one (0.12 m^2)
    # but a 45 degree one across the long side: 0.30 m x 0.20 sqrt(2) m, both halves on the ground.
    assert found[0].area == pytest.approx(0.30 * 0.20 * 2**0.5, rel=1e-6)
    assert resting_area(upper.mesh, upper.base_plane) == pytest.approx(found[0].area, rel=1e-6)
    assert lower.base_plane is None and lower.on_ground and upper.on_ground
