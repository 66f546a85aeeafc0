"""The crowd benchmark family (circle and square crossing, sfw_rl.worlds.crowd): valid, seeded, as
specified, selectable from the scenario config group."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from sfw_rl.sim.maps import build_world_tensors
from sfw_rl.sim.path import GridPlanner
from sfw_rl.sim.world import load_world
from sfw_rl.worlds import CrowdConfig, CrowdGenerator, resolve_scenarios, scenario_config, validate_scenario

CONF = Path(__file__).resolve().parents[1] / "conf" / "scenario"


@pytest.fixture(scope="module")
def world():
    return load_world("crowd")


@pytest.mark.parametrize("pattern", ["circle", "square"])
def test_scenarios_are_valid_and_spaced(world, pattern):
    cfg = CrowdConfig(pattern=pattern, people=6)
    scenarios = CrowdGenerator(world, cfg).sample(40, seed=3)
    planner = GridPlanner(build_world_tensors(world), 0.4)
    for sc in scenarios:
        assert validate_scenario(world, sc, planner) == [], sc.name
        assert len(sc.pedestrians) == 6
        ends = np.array([[p.start, p.waypoints[-1]] for p in sc.pedestrians])  # [P, 2, 2]
        starts, goals = ends[:, 0], ends[:, 1]
        gap = np.linalg.norm(starts[:, None] - starts[None], axis=-1) + 10 * np.eye(6)
        assert gap.min() >= 2 * cfg.ped_radius + cfg.discomfort - 1e-3
        assert np.linalg.norm(goals - np.array(sc.goal), axis=-1).min() >= 1.0
        assert np.linalg.norm(starts - np.array(sc.start[:2]), axis=-1).min() >= 0.4 + cfg.ped_radius
        if pattern == "circle":
            assert np.allclose(goals, -starts, atol=1e-3)  # the antipodal point
            r = np.linalg.norm(starts, axis=-1)
            assert ((r > cfg.radius - np.sqrt(2) * cfg.noise - 1e-3) & (r < cfg.radius + np.sqrt(2) * cfg.noise
                                                                        + 1e-3)).all()
            assert sc.start[:2] == (0.0, -cfg.radius) and sc.goal == (0.0, cfg.radius)
        else:
            assert (np.sign(starts[:, 0]) != np.sign(goals[:, 0])).all()  # opposite halves of the square
            assert (np.abs(ends) <= cfg.width / 2 + 1e-3).all()


def test_seeded(world):
    gen = CrowdGenerator(world, CrowdConfig(people=5))
    a, b = gen.sample(10, seed=0), gen.sample(10, seed=0)
    assert a == b
    assert gen.sample(4, seed=0) == a[:4]  # scenario i depends on (seed, i) only
    assert gen.sample(10, seed=1) != a
    assert len({sc.pedestrians for sc in a}) == 10


def test_config_files_select_the_family():
    for name, pattern in (("circle_crossing", "circle"), ("square_crossing", "square")):
        cfg = scenario_config(OmegaConf.load(CONF / f"{name}.yaml"))
        assert cfg.source == "crowd" and cfg.crowd.pattern == pattern
        (world, scenarios), = resolve_scenarios(cfg)
        assert world.name == "crowd" and len(scenarios) == cfg.num_scenarios
        assert all(sc.name.startswith(pattern) for sc in scenarios)
    cfg = OmegaConf.load(CONF / "circle_crossing.yaml")
    cfg.crowd.people = 10
    cfg.num_scenarios = 3
    (_, scenarios), = resolve_scenarios(cfg)
    assert [len(sc.pedestrians) for sc in scenarios] == [10, 10, 10]


@pytest.mark.parametrize("override, message", [
    ({"pattern": "triangle"}, "scenario.crowd.pattern: expected one of circle, square"),
    ({"radius": -1.0}, "scenario.crowd.radius: must be > 0"),
    ({"radius": 9.0}, "scenario.crowd: the robot start"),
    ({"people": 60, "max_attempts": 50}, "scenario.crowd: no room for person"),
])
def test_bad_settings_fail_with_one_line(world, override, message):
    with pytest.raises(ValueError, match=f"^{message}") as err:
        CrowdGenerator(world, CrowdConfig(**override)).sample(1)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("pattern", ["circle", "square"])
def test_the_family_centres_on_the_middle_of_any_world(world, pattern):
    """The same draw in the crowd floor moved to x 100-116, y 40-56 is the crowd world's draw moved with it
    (to the rounding of the people's 3-decimal coordinates), so an open layout of a user's anywhere hosts it."""
    import yaml

    from sfw_rl.sim.world import parse_world

    shift = np.array([108.0, 48.0])
    data = yaml.safe_load((Path(world.path)).read_text())
    data["bounds"] = [b + shift[i % 2] for i, b in enumerate(data["bounds"])]
    data["walls"] = [{**w, "points": [[x + shift[0], y + shift[1]] for x, y in w["points"]]} for w in data["walls"]]
    data["scenarios"] = {"any": {"robot": {"start": [108.0, 44.0, 1.571], "goal": [108.0, 52.0]}}}
    moved = parse_world(data, "moved.yaml")
    cfg = CrowdConfig(pattern=pattern, people=6)
    for a, b in zip(CrowdGenerator(world, cfg).sample(4, seed=3), CrowdGenerator(moved, cfg).sample(4, seed=3),
                    strict=True):
        assert np.allclose(np.asarray(b.start[:2]) - shift, a.start[:2]) and b.start[2] == a.start[2]
        assert np.allclose(np.asarray(b.goal) - shift, a.goal)
        assert len(a.pedestrians) == len(b.pedestrians) == 6
        for pa, pb in zip(a.pedestrians, b.pedestrians, strict=True):
            assert np.allclose(np.asarray(pb.start) - shift, pa.start, atol=1e-3)
            assert np.allclose(np.asarray(pb.waypoints) - shift, pa.waypoints, atol=1e-3)
