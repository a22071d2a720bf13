import json

import pytest

from aerial_print_env.geometry import load_plan, save_plan


def test_round_trip(dome_plan, tmp_path):
    path = save_plan(dome_plan, tmp_path)
    data = json.loads(path.read_text())
    for key in ("feasible", "cost", "cv", "mesh_volume_m3", "fleet", "tree", "chunks"):
        assert key in data
    assert data["fleet"] == pytest.approx([0.004] * 8)
    first = data["chunks"][0]
    assert set(first) >= {"id", "volume_m3", "uav", "order", "stl", "base_plane", "bounds"}
    assert first["base_plane"] == "ground"
    assert all("normal" in c["base_plane"] for c in data["chunks"][1:] if c["base_plane"] != "ground")
    assert "plane" in data["tree"] and {"negative", "positive"} <= set(data["tree"])

    back = load_plan(tmp_path)
    assert back.cv == dome_plan.cv and back.cost == dome_plan.cost
    assert back.capacities_m3 == dome_plan.capacities_m3 and back.phi_max == dome_plan.phi_max
    assert list(back.tree.planes()) == list(dome_plan.tree.planes())
    for a, b in zip(back.chunks, dome_plan.chunks):
        assert (a.id, a.order, a.uav, a.base_plane, a.bounds, a.on_ground) == (
            b.id, b.order, b.uav, b.base_plane, b.bounds, b.on_ground)
        assert a.volume_m3 == b.volume_m3
        assert a.mesh.is_watertight
        assert a.mesh.volume == pytest.approx(b.volume_m3, rel=1e-5)  # STL stores float32 vertices


def test_load_refuses_other_json(tmp_path):
    (tmp_path / "plan.json").write_text(json.dumps({"format": "something else"}))
    with pytest.raises(ValueError, match="not a chunk plan"):
        load_plan(tmp_path)
    with pytest.raises(FileNotFoundError):
        load_plan(tmp_path / "nowhere")
