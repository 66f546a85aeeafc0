"""World files: the shipped world loads, and malformed files fail with one line naming file and field."""

import copy

import pytest
import yaml

from sfw_rl.sim.world import WorldError, load_world, parse_world
from tests.conftest import room_world


def test_default_world_loads_with_scenarios():
    w = load_world("default")
    assert {"crossing", "passing", "overtaking"} <= set(w.scenarios)
    assert w.segments.shape[1] == 4 and len(w.segments) >= 4
    assert w.scenario("passing").pedestrians[0].cyclic is False


def _error(data, tmp_path, name="bad.yaml") -> str:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(WorldError) as e:
        load_world(path)
    msg = str(e.value)
    assert "\n" not in msg
    assert str(path) in msg
    return msg


def test_missing_field(tmp_path):
    data = room_world()
    del data["bounds"]
    assert "bounds: missing required field" in _error(data, tmp_path)


def test_missing_nested_field(tmp_path):
    data = room_world()
    del data["scenarios"]["empty"]["robot"]["goal"]
    assert "scenarios.empty.robot.goal: missing required field" in _error(data, tmp_path)


def test_wrong_type(tmp_path):
    data = room_world()
    data["scenarios"]["empty"]["pedestrians"] = [{"start": [2, 2], "waypoints": [[3, 3]], "speed": "fast"}]
    msg = _error(data, tmp_path)
    assert "scenarios.empty.pedestrians[0].speed" in msg and "number" in msg


def test_unknown_field(tmp_path):
    data = room_world()
    data["scenarios"]["empty"]["robto"] = {}
    assert "scenarios.empty.robto: unknown field" in _error(data, tmp_path)


def test_self_intersecting_wall(tmp_path):
    data = room_world()
    data["walls"].append({"points": [[2, 2], [4, 4], [4, 2], [2, 4]]})
    msg = _error(data, tmp_path)
    assert "walls[1].points" in msg and "self-intersecting" in msg


def test_degenerate_wall(tmp_path):
    data = room_world()
    data["walls"].append({"points": [[2, 2], [2, 2]]})
    msg = _error(data, tmp_path)
    assert "walls[1].points[1]" in msg and "degenerate" in msg


def test_start_inside_a_wall(tmp_path):
    data = room_world()
    data["walls"].append({"points": [[1.0, 3.0], [1.0, 7.0]]})
    msg = _error(data, tmp_path)
    assert "scenarios.empty.robot.start" in msg and "inside a wall" in msg


def test_start_inside_box_obstacle(tmp_path):
    data = room_world(obstacles=[{"box": {"center": [1.0, 5.0], "size": [1.0, 1.0]}}])
    assert "scenarios.empty.robot.start" in _error(data, tmp_path)


def test_invalid_yaml_names_line(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("name: x\nbounds: [0, 0\n")
    with pytest.raises(WorldError, match=r"broken.yaml: line \d+: not valid YAML"):
        load_world(path)


def test_unknown_world_name():
    with pytest.raises(WorldError, match="no such world file"):
        load_world("no_such_world")


def test_boxes_and_circles_become_geometry():
    w = parse_world(room_world(obstacles=[{"box": {"center": [5, 5], "size": [1, 2]}},
                                          {"circle": {"center": [3, 3], "radius": 0.5}}]))
    assert len(w.segments) == 4 + 4 and w.circles.shape == (1, 3)
    assert abs(w.clearance([[5.0, 7.0]])[0] - 1.0) < 1e-9


def test_parse_does_not_mutate_input():
    data = room_world()
    before = copy.deepcopy(data)
    parse_world(data)
    assert data == before
