import math

import pytest

from aerial_print_env.config import CONFIG_DIR, ConfigError, SearchConfig, load_config


def test_dome_yaml_is_the_paper_case():
    cfg = load_config(CONFIG_DIR / "dome.yaml")
    assert cfg.mesh == "dome"
    assert cfg.fleet.capacities_m3 == pytest.approx((0.004,) * 8)
    assert cfg.search.cost == "lookahead"


@pytest.mark.parametrize("name", sorted(p.name for p in CONFIG_DIR.glob("*.yaml")))
def test_every_shipped_config_loads(name):
    load_config(CONFIG_DIR / name)


def test_unknown_search_key_is_named(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("search:\n  beam_width: 3\n")
    with pytest.raises(ConfigError, match=r"unknown config key 'search\.beam_width'"):
        load_config(path)


@pytest.mark.parametrize(
    "override, pattern",
    [
        ({"search": {"w_inner": 0}}, r"search\.w_inner' must be >= 1, got 0"),
        ({"search": {"cost": "entropy"}}, r"search\.cost' must be one of"),
        ({"search": {"phi_conn_deg": 90.0}}, r"search\.phi_conn_deg' must be < 90"),
        ({"search": {"material_factor": 0.0}}, r"search\.material_factor' must be > 0"),
        ({"search": {"weight_overhang": -0.1}}, r"search\.weight_overhang' must be >= 0"),
        ({"search": {"weight_overhang": float("nan")}}, r"search\.weight_overhang' must be finite"),
        ({"search": {"weight_overhang": "much"}}, r"search\.weight_overhang"),
        ({"fleet": {"count": 0}}, r"fleet\.count' must be >= 1, got 0"),
    ],
)
def test_out_of_range_values_are_named(override, pattern):
    with pytest.raises(ConfigError, match=pattern):
        load_config(None, override)


def test_phi_max_is_min_of_both_limits():
    cfg = SearchConfig(phi_conn_deg=30.0)
    assert cfg.phi_max(math.radians(60)) == pytest.approx(math.radians(30))
    assert cfg.phi_max(math.radians(20)) == pytest.approx(math.radians(20))
