"""The paper's worlds and test episodes, the training scenario generator, the config group and rendering."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from omegaconf import OmegaConf

from sfw_rl.sim.maps import build_world_tensors
from sfw_rl.sim.path import GridPlanner
from sfw_rl.sim.simulator import Simulator
from sfw_rl.sim.world import WORLDS_DIR, PedestrianSpec, Randomisation, load_world, parse_world
from sfw_rl.worlds import (
    PAPER_EPISODES,
    GeneratorConfig,
    ScenarioConfig,
    ScenarioGenerator,
    holdout_conflict,
    resolve_scenarios,
    scenario_config,
    validate_scenario,
)
from sfw_rl.worlds.__main__ import main
from sfw_rl.worlds.check import people_rollout, route_problems
from sfw_rl.worlds.generator import Polyline, _FreeSpace, _leg_samples, _unit_steps

ROBOT_RADIUS = 0.4
CONF = Path(__file__).resolve().parents[1] / "conf" / "scenario"
# the paper's start poses and goals (docs/worlds.md): (start x, y, yaw), (goal x, y)
PAPER_TABLE = {
    "ep01": ((8.80, 8.32, -3.000), (2.49, 8.11)),
    "ep02": ((1.50, 8.51, -1.571), (0.76, 2.00)),
    "ep03": ((8.77, 3.479, -3.139), (8.70, 0.369)),
    "ep04": ((3.90, 3.50, -1.576), (1.15, -8.20)),
    "ep05": ((8.65, 1.00, -2.610), (6.20, -8.02)),
    "ep06": ((1.29, -8.00, 0.100), (7.30, -7.15)),
    "ep07": ((-0.30, -4.50, 1.570), (0.60, 2.00)),
    "ep08": ((-5.00, 4.25, 0.000), (0.60, 4.20)),
    "ep09": ((0.60, 4.25, -1.570), (0.60, -4.50)),
    "ep10": ((2.50, 4.00, 0.000), (2.50, -1.00)),
}
WORLDS = ("paper_train", "paper_test")


@pytest.fixture(scope="module")
def worlds():
    return {name: load_world(name) for name in WORLDS}


@pytest.fixture(scope="module")
def generator(worlds):
    return ScenarioGenerator(worlds["paper_train"])


@pytest.fixture(scope="module")
def generated(generator):
    return generator.sample(1000, seed=0)  # no timing here: tests never time the machine


# ------------------------------------------------------------------------------ the paper's episodes


def test_twelve_episodes_with_the_papers_poses(worlds):
    assert len(PAPER_EPISODES) == 12
    for world_name, name in PAPER_EPISODES:
        sc = worlds[world_name].scenario(name)
        assert sc.description and 60 <= sc.time_limit <= 90
        assert sc.pedestrians, f"{name} has nobody to interact with"
        if name in PAPER_TABLE:
            start, goal = PAPER_TABLE[name]
            np.testing.assert_allclose(sc.start, start, atol=1e-3, err_msg=name)
            np.testing.assert_allclose(sc.goal, goal, atol=1e-3, err_msg=name)
    assert any(p.behaviour == "static" for p in worlds["paper_train"].scenario("ep03").pedestrians)
    assert len(worlds["paper_test"].scenario("ep11").pedestrians) >= 6


@pytest.mark.parametrize("world_name", WORLDS)
def test_every_scenario_is_valid_with_a_clear_global_path(worlds, world_name):
    world = worlds[world_name]
    wt = build_world_tensors(world)
    planner = GridPlanner(wt, ROBOT_RADIUS)  # the simulator's own planner settings
    for name, sc in world.scenarios.items():
        assert validate_scenario(world, sc, planner) == [], name
        for xy in (sc.start[:2], sc.goal):
            assert world.clearance(np.asarray(xy)) >= 0.5, f"{name}: {xy} closer than 0.5 m to a wall"
        path = planner.plan(np.asarray(sc.start[:2]), np.asarray(sc.goal))
        assert world.clearance(path).min() >= ROBOT_RADIUS, name
        assert wt.distance_at(torch.as_tensor(path, dtype=torch.float32)).min() >= ROBOT_RADIUS, name


def test_hand_made_training_scenarios_respect_the_holdout(worlds):
    world = worlds["paper_train"]
    held = [world.scenario(f"ep{i:02d}") for i in range(1, 7)]
    training = [sc for name, sc in world.scenarios.items() if not name.startswith("ep")]
    assert training
    for sc in training:
        assert holdout_conflict(sc.start, sc.goal, held, 1.0 + np.sqrt(2) * 0.2) is None, sc.name


@pytest.mark.parametrize("world_name", WORLDS)
def test_people_follow_their_routes_without_crossing_walls(worlds, world_name):
    """All scenarios of a world in one batch, randomised as at training time, 30 s with the robot still."""
    world = worlds[world_name]
    scenarios = list(world.scenarios.values())
    assert route_problems(world, scenarios, 30.0) == []


@pytest.mark.parametrize("world_name", ["rooms", "hall", "lcorridor"])
def test_the_reporting_layouts_hold_valid_scenarios_and_generate_more(world_name):
    """The three layouts nothing is trained or chosen on (README "Results"): their hand-made scenario is
    valid and its people follow their routes, and the generator draws valid scenarios in them."""
    world = load_world(world_name)
    planner = GridPlanner(build_world_tensors(world), ROBOT_RADIUS)
    for name, sc in world.scenarios.items():
        assert validate_scenario(world, sc, planner) == [], name
    scenarios = list(world.scenarios.values())
    assert route_problems(world, scenarios, 30.0) == []
    drawn = ScenarioGenerator(world, GeneratorConfig(holdout=[])).sample(4, seed=1)
    assert all(validate_scenario(world, sc, planner, ROBOT_RADIUS, 0.35) == [] for sc in drawn)


@pytest.mark.parametrize("world_name", WORLDS)
def test_people_meet_the_robot_where_the_episode_says(worlds, world_name):
    """Without randomisation, someone comes within 1 m of a robot driving its global path at 0.45 m/s
    (1 s to get going): the people's timing creates the interaction the episode is about."""
    world = worlds[world_name]
    scenarios = [replace(sc, randomisation=Randomisation()) for sc in world.scenarios.values()]
    sim, pos, _ = people_rollout(world, scenarios, 40.0)
    times = torch.arange(pos.shape[1]) * sim.cfg.dt
    for b, (sc, path) in enumerate(zip(scenarios, sim.global_paths(), strict=True)):
        line = Polyline(path)
        robot = torch.as_tensor(line.at(np.clip((times.numpy() - 1.0) * 0.45, 0.0, line.length)))
        gap = torch.linalg.vector_norm(pos[b, :, : len(sc.pedestrians)] - robot[:, None], dim=-1)
        assert gap.min() < 1.0, f"{sc.name}: nobody meets the robot (closest {gap.min():.2f} m)"


# ------------------------------------------------------------------------------ generator


@pytest.mark.integration
def test_generator_makes_1000_valid_reachable_scenarios(worlds, generator, generated):
    scenarios = generated
    world = worlds["paper_train"]
    assert len({s.name for s in scenarios}) == 1000
    fine = GridPlanner(build_world_tensors(world), ROBOT_RADIUS)  # the simulator's 0.1 m planner
    for k, sc in enumerate(scenarios):
        assert validate_scenario(world, sc, generator.planner) == [], sc.name
        if k < 100:
            assert validate_scenario(world, sc, fine) == [], sc.name
        assert 0 <= len(sc.pedestrians) <= 8
        length = Polyline(generator.planner.plan(np.asarray(sc.start[:2]), np.asarray(sc.goal))).length
        assert 4.0 <= length <= 12.0
        assert 0 < sc.time_limit <= 90.0


def test_generator_never_produces_a_held_out_episode(worlds, generated):
    world = worlds["paper_train"]
    held = [world.scenario(f"ep{i:02d}") for i in range(1, 7)]
    for sc in generated:
        assert holdout_conflict(sc.start, sc.goal, held, 1.0) is None, sc.name


def test_generator_covers_every_pattern(generated):
    scenarios = generated
    text = " ".join(s.description for s in scenarios)
    for pattern in ("passing", "overtaking", "crossing", "standing"):
        assert pattern in text
    counts = {len(s.pedestrians) for s in scenarios}
    assert {0, 8} <= counts
    assert any(p.group is not None for s in scenarios for p in s.pedestrians)


def test_generator_is_deterministic(generator):
    a, b = generator.sample(4, seed=7), generator.sample(6, seed=7)
    assert a == b[:4]
    assert a != generator.sample(4, seed=8)


def test_generator_draws_the_same_scenarios_in_worker_processes(generator, monkeypatch):
    """Shares drawn in worker processes come back in index order and equal the ones drawn in-process."""
    import sfw_rl.worlds.generator as generator_module

    monkeypatch.setattr(generator_module, "_PARALLEL_MIN", 4)  # read in this process only
    assert generator.sample(7, seed=11, processes=2) == generator.sample(7, seed=11)


def test_free_space_lookups_match_their_plain_forms(worlds):
    """The generator's fast clearance lookup is the distance field's value minus half a cell diagonal, -inf
    off the map, exactly; its leg samples are the plain linspace interpolation."""
    wt = build_world_tensors(worlds["paper_train"])
    free = _FreeSpace(wt)
    field = wt.distance.double().numpy()
    h, w = field.shape
    rng = np.random.default_rng(0)
    lo = np.array(wt.origin) - 1.0
    hi = np.array(wt.origin) + np.array([w, h]) * wt.resolution + 1.0
    xy = rng.uniform(lo, hi, (5000, 2))
    col = np.floor((xy[:, 0] - wt.origin[0]) / wt.resolution).astype(int)
    row = np.floor((xy[:, 1] - wt.origin[1]) / wt.resolution).astype(int)
    inside = (row >= 0) & (row < h) & (col >= 0) & (col < w)
    expected = np.full(len(xy), -np.inf)
    expected[inside] = field[row[inside], col[inside]] - wt.resolution * np.sqrt(0.5)
    assert 0 < inside.mean() < 1
    np.testing.assert_array_equal(free.clearance(xy), expected)
    np.testing.assert_array_equal(free.clearance(xy.reshape(50, 100, 2)), expected.reshape(50, 100))
    assert free.clearance(xy[0]) == expected[0]
    pts = np.array([[0.0, 0.0], [1.0, 0.5], [1.0, 3.0]])
    n = int(np.ceil(2.5 / 0.1)) + 1
    t = np.linspace(0.0, 1.0, n)[None, :, None]
    legs = (pts[:-1, None] + t * (pts[1:] - pts[:-1])[:, None]).reshape(-1, 2)
    np.testing.assert_array_equal(_leg_samples(pts), legs)
    with pytest.raises(ValueError):
        _unit_steps(n)[0, 0, 0] = 1.0  # shared between calls, so read-only


def test_generated_people_follow_their_routes(worlds, generated):
    """Generated scenarios form a simulator bank, and their people walk their routes without stalling."""
    scenarios = generated[:64]
    assert route_problems(worlds["paper_train"], scenarios, 30.0) == []


def test_generator_refuses_bad_ranges(worlds):
    with pytest.raises(ValueError, match="min_people"):
        ScenarioGenerator(worlds["paper_train"], GeneratorConfig(min_people=5, max_people=2))
    with pytest.raises(ValueError, match="slow_speed"):
        ScenarioGenerator(worlds["paper_train"], GeneratorConfig(slow_speed=[0.3, 0.6]))
    with pytest.raises(ValueError, match="holdout"):
        ScenarioGenerator(worlds["paper_test"])  # paper_test has no ep01-ep06


def test_generator_names_the_limit_a_small_world_cannot_meet():
    """A 3 x 3 m room: no roadmap route reaches min_path_length, said before any draw, with the numbers;
    with the limit lowered it draws scenarios."""
    from sfw_rl.sim.world import parse_world

    room = parse_world({"name": "box", "bounds": [0, 0, 3, 3],
                        "walls": [{"points": [[0, 0], [3, 0], [3, 3], [0, 3]], "closed": True}],
                        "scenarios": {"across": {"robot": {"start": [0.5, 0.5, 0.0], "goal": [2.5, 2.5]}}}},
                       "box.yaml")
    with pytest.raises(ValueError, match=r"^box: its longest roadmap route is \d\.\d m, shorter than "
                                         r"scenario\.generator\.min_path_length=4; lower it, or widen"):
        ScenarioGenerator(room, GeneratorConfig(holdout=[]))
    assert len(ScenarioGenerator(room, GeneratorConfig(holdout=[], min_path_length=1.0)).sample(2, 0)) == 2


def test_a_roadmap_too_large_to_build_is_refused_and_a_large_one_announced(monkeypatch):
    """Floyd-Warshall over the roadmap is O(n^3) in time and n^2 in memory: a 60 x 60 m open floor at the
    default spacing (~14,000 nodes, about an hour) is refused before any of it is computed, naming the
    setting that helps; past the warning count the generator says what the table costs."""
    import sfw_rl.worlds.generator as generator
    from sfw_rl.sim.world import parse_world

    def floor(side: float):
        return parse_world({"name": "floor", "bounds": [0, 0, side, side],
                            "walls": [{"points": [[0, 0], [side, 0], [side, side], [0, side]], "closed": True}],
                            "scenarios": {"a": {"robot": {"start": [0.6, 0.6, 0.0], "goal": [side - 0.6] * 2}}}},
                           "floor.yaml")

    with pytest.raises(ValueError, match=r"^floor: the scenario generator's roadmap would have 13,924 nodes: .*"
                                         r"~85 min.*scenario\.generator\.node_spacing=1\.1 \(now 0\.5 m\) brings it "
                                         r"to about 3,000$"):
        ScenarioGenerator(floor(60.0), GeneratorConfig(holdout=[]))
    with pytest.raises(ValueError, match=r"^floor: too little free space for a roadmap \(no point keeps 1\.5 m"):
        ScenarioGenerator(floor(2.0), GeneratorConfig(holdout=[], node_clearance=1.5))
    monkeypatch.setattr(generator, "_ROADMAP_WARN_NODES", 100)
    with pytest.warns(RuntimeWarning, match=r"^floor: the scenario generator's roadmap has 196 nodes") as caught:
        ScenarioGenerator(floor(8.0), GeneratorConfig(holdout=[]))
    assert Path(caught[0].filename).name == "test_worlds.py"  # it points at the line that made the generator


def _corridor_between_blocks():
    """An L-shaped 2.2 m corridor whose walls are three solid boxes, far from the origin: the boxes' insides
    are larger than the corridor, so a roadmap that took them for free space would live in them."""
    from sfw_rl.sim.world import parse_world

    return parse_world({
        "name": "blocks", "bounds": [100, 200, 120, 215],
        "walls": [{"points": [[100, 200], [120, 200], [120, 215], [100, 215]], "closed": True}],
        "obstacles": [{"box": {"center": [103.0, 208.6], "size": [6.0, 12.8]}},
                      {"box": {"center": [109.0, 210.5], "size": [6.0, 9.0]}},
                      {"box": {"center": [114.9, 208.6], "size": [5.8, 12.8]}}],
        "scenarios": {"corner": {"robot": {"start": [101.2, 201.1, 0.0], "goal": [118.9, 213.5]}}}}, "blocks.yaml")


def test_a_solid_box_is_no_free_space_for_the_generator_or_the_validity_check():
    """A box is solid inside (like a circle): no roadmap node lies in one, the generator draws its scenarios
    in the corridor around the boxes, and validate_scenario refuses a start or a walker inside a box however
    far that point is from the box's edges."""
    world = _corridor_between_blocks()
    gen = ScenarioGenerator(world, GeneratorConfig(holdout=[]))
    nodes = gen.roadmap.nodes
    assert len(nodes) > 100 and not world.inside_solid(nodes).any()
    assert (nodes[:, 1] < 202.2).any() and (nodes[:, 0] > 117.8).any()  # both legs of the L
    scenarios = gen.sample(8, seed=0)
    planner = GridPlanner(build_world_tensors(world), robot_radius=ROBOT_RADIUS)
    for sc in scenarios:
        assert not validate_scenario(world, sc, planner, ROBOT_RADIUS, 0.35)
        assert not world.inside_solid(np.asarray([sc.start[:2], sc.goal])).any()
    inside = (103.0, 208.6)  # 2.9 m from the nearest edge of its box
    assert world.clearance(np.asarray(inside)) > 2.0
    sc = scenarios[0]
    bad_start = replace(sc, start=(*inside, 0.0))
    assert any("robot start" in e for e in validate_scenario(world, bad_start, planner, ROBOT_RADIUS, 0.35))
    walker = PedestrianSpec(start=(102.5, 208.0), waypoints=((103.5, 212.0),), cyclic=False)  # all in the box
    errors = validate_scenario(world, replace(sc, pedestrians=(walker,)), planner, ROBOT_RADIUS, 0.35)
    assert errors == ["pedestrian 0: route leaves the free space (clearance < 0.35 m)"]
    # a reset's jitter that would put the robot deep inside a box falls back to the nominal start
    sim = Simulator(world, batch_size=64, scenarios=[replace(sc, randomisation=Randomisation(start_jitter=3.0))])
    start = sim.reset().pose[:, :2].double().numpy()
    assert not world.inside_solid(start).any() and (np.abs(start - sc.start[:2]) > 1e-6).any()
    # the crowd benchmark's robot goal, the middle of the bounds (110, 207.5) + radius: 2 m deep in a block
    from sfw_rl.worlds import CrowdConfig, CrowdGenerator

    with pytest.raises(ValueError, match=r"^scenario\.crowd: the robot goal \(110\.00, 210\.50\) is not in blocks'"):
        CrowdGenerator(world, CrowdConfig(radius=3.0))


# ------------------------------------------------------------------------------ config group


def test_config_group_files():
    files = {p.stem: yaml.safe_load(p.read_text()) for p in CONF.glob("*.yaml")}
    assert set(files) >= {"train", "paper", "default", "validation", "fresh", "selection"}
    for name, data in files.items():  # a file that extends another of the group (as Hydra composes it)
        if "defaults" in data:
            (parent,) = data.pop("defaults")
            files[name] = OmegaConf.to_container(OmegaConf.merge(files[parent], data))
    typed = {name: scenario_config(data) for name, data in files.items()}  # unknown keys would fail here
    assert typed["train"] == ScenarioConfig() and files["train"] == {}, "defaults live in the schema, not train.yaml"
    assert [(e.world, e.scenario) for e in typed["paper"].episodes] == list(PAPER_EPISODES)
    assert typed["validation"] == replace(ScenarioConfig(), num_scenarios=64, seed=1, include_world_scenarios=False)
    # the reporting set: neither the training seed (0) nor the one that picks best.pt (1)
    assert typed["fresh"] == replace(ScenarioConfig(), num_scenarios=256, seed=2, include_world_scenarios=False)
    # the set that chooses between finished trainings: a fourth seed, apart from all three
    assert typed["selection"] == replace(ScenarioConfig(), num_scenarios=256, seed=3, include_world_scenarios=False)
    # a layout of one's own (README "Results"): world required, nothing held out, 128 scenarios of seed 1
    assert typed["layout"] == replace(ScenarioConfig(), world="", num_scenarios=128, seed=1,
                                      include_world_scenarios=False, generator=replace(GeneratorConfig(), holdout=[]))
    with pytest.raises(ValueError, match=r"^scenario\.world: no world given"):
        resolve_scenarios(typed["layout"])
    groups = resolve_scenarios(typed["paper"])
    assert [(w.name, len(s)) for w, s in groups] == [("paper_train", 6), ("paper_test", 6)]
    (world, default), = resolve_scenarios(typed["default"])
    assert world.name == "default" and len(default) == len(world.scenarios)
    for name, cfg in typed.items():  # every named set (one file per episode too) points at real scenarios
        if cfg.source == "named":
            assert resolve_scenarios(cfg), name


def test_training_set_adds_hand_made_scenarios_but_no_test_episode():
    (world, scenarios), = resolve_scenarios({"num_scenarios": 3})
    names = [s.name for s in scenarios]
    assert len(names) == 3 + sum(not n.startswith("ep") for n in world.scenarios)
    assert not any(n.startswith("ep") for n in names)


# ------------------------------------------------------------------------------ command line


def test_show_writes_a_png(tmp_path):
    out = tmp_path / "ep10.png"
    assert main(["show", "paper_test", "ep10", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main(["show", "default", "--out", str(tmp_path / "all.png")]) == 0
    assert (tmp_path / "all.png").stat().st_size > 0


def test_check_passes_every_shipped_world(capsys):
    # the checks the suite applies to the paper's worlds, on every world file in worlds/, by the command users run
    assert main(["check"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(list(WORLDS_DIR.glob("*.yaml"))) and all(": ok (" in line for line in out), out


def test_check_names_what_a_bad_scenario_gets_wrong(tmp_path, capsys):
    """A person standing on the robot, a walker whose turning point hugs a wall (the wall holds them off it:
    stuck), and a person walking through a wall: one line each, status 1; a file that does not load is listed
    as invalid."""
    room = {"name": "bad", "bounds": [0, 0, 10, 6],
            "walls": [{"points": [[0, 0], [10, 0], [10, 6], [0, 6]], "closed": True},
                      {"points": [[5, 0], [5, 4]]}],
            "obstacles": [{"circle": {"center": [1.0, 1.0], "radius": 0.5}}],
            "scenarios": {
                "on_robot": {"robot": {"start": [2.5, 1.5, 0.0], "goal": [8.0, 1.0]},
                             "pedestrians": [{"start": [2.9, 1.5], "behaviour": "static"}]},
                "hugging": {"robot": {"start": [1.0, 5.0, 0.0], "goal": [8.0, 5.0]},
                            "pedestrians": [{"start": [2.0, 3.0], "waypoints": [[4.8, 2.0], [2.0, 2.0]],
                                             "cyclic": False, "speed": 0.4}]},
                "through": {"robot": {"start": [1.0, 5.0, 0.0], "goal": [8.0, 5.0]},
                            "pedestrians": [{"start": [3.0, 1.5], "waypoints": [[7.0, 1.5]], "cyclic": False}]}}}
    (tmp_path / "bad.yaml").write_text(yaml.safe_dump(room))
    (tmp_path / "broken.yaml").write_text("name: broken\nbounds: [0, 0]\n")
    assert main(["check", "--no-generator", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    assert "broken: invalid: " in out and "bad: " in out
    assert "  on_robot: pedestrian 0: starts on top of the robot" in out
    assert "  through: pedestrian 0: route crosses a wall" in out
    assert "  hugging p0: stuck at (4.28, 2.0) after 30 s (a wall in the way, or a waypoint too close" in out
    assert main(["check", "--seconds", "0", str(tmp_path)]) == 2
    # what evaluate prints before it runs such a world: the file's own scenarios only, naming file and scenario
    from sfw_rl.worlds.check import scenario_warnings

    world = load_world(tmp_path / "bad.yaml")
    lines = scenario_warnings(world, list(world.scenarios.values()))
    assert f"{tmp_path / 'bad.yaml'}: scenarios.through: pedestrian 0: route crosses a wall" in lines
    assert len(lines) == 4 and scenario_warnings(world, [replace(world.scenarios["through"], name="gen")]) == []


def test_list_reads_world_files_and_folders_given_to_it(tmp_path, capsys):
    import shutil

    from sfw_rl.sim.world import WORLDS_DIR

    mine = tmp_path / "mine"
    mine.mkdir()
    shutil.copy(WORLDS_DIR / "default.yaml", mine / "lab.yaml")
    (tmp_path / "broken.yaml").write_text("walls: 3\n")
    assert main(["list", str(mine)]) == 0
    listing = capsys.readouterr().out
    assert "crossing" in listing and "paper_train" not in listing  # only the folder given
    assert main(["list", str(mine / "lab.yaml"), str(tmp_path / "broken.yaml")]) == 1  # a bad file: status 1
    out = capsys.readouterr().out.splitlines()
    assert any(line.startswith("broken: invalid: ") for line in out) and "crossing" in "\n".join(out)
    assert main(["list", str(tmp_path / "nowhere")]) == 2
    assert capsys.readouterr().err == f"error: {tmp_path / 'nowhere'}: no such world file or folder\n"
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["list", str(empty)]) == 2
    assert capsys.readouterr().err == f"error: {empty}: no world files (*.yaml) in this folder\n"


def test_list_and_errors(capsys):
    assert main(["list"]) == 0
    listing = capsys.readouterr().out
    assert "paper_train" in listing and "ep12" in listing and "Ep 10" in listing
    assert main(["show", "no_such_world"]) == 2
    assert main(["show", "paper_train", "ep12"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("error: ") for line in err)


def test_generator_draws_inside_the_building_its_scenarios_use():
    """A closed square building in bounds four times its area: the ring between its outer wall and the bounds
    is free space to the walls alone, and the largest part of the roadmap. The generator draws where the
    world's own scenarios are, inside."""
    world = parse_world({
        "name": "building",
        "bounds": [0.0, 0.0, 20.0, 20.0],
        "walls": [{"points": [[5.0, 5.0], [15.0, 5.0], [15.0, 15.0], [5.0, 15.0]], "closed": True},
                  {"points": [[10.0, 5.0], [10.0, 12.0]]}],  # a partition with a 3 m gap at the top
        "scenarios": {"across": {"robot": {"start": [7.0, 7.0, 0.0], "goal": [13.0, 7.0]}}},
    })
    gen = ScenarioGenerator(world, GeneratorConfig(holdout=[]))
    inside = (gen.roadmap.nodes > 5.0).all(1) & (gen.roadmap.nodes < 15.0).all(1)
    assert inside.all() and len(gen.roadmap.nodes) > 100
    for s in gen.sample(8, seed=0):
        for p in (s.start[:2], s.goal[:2]):
            assert 5.0 < p[0] < 15.0 and 5.0 < p[1] < 15.0, (s.name, p)


def test_scenario_anchors_see_past_no_wall():
    """A start 0.1 m from a thin wall marks the nearest node on its own side, however many nodes lie nearer
    across the wall; a point that sees no node marks nothing."""
    from sfw_rl.worlds.generator import near_visible_nodes

    world = parse_world({"name": "w", "bounds": [0.0, 0.0, 20.0, 2.0],
                         "walls": [{"points": [[2.0, 0.0], [2.0, 2.0]]}, {"points": [[10.0, 0.0], [10.0, 2.0]]}],
                         "scenarios": {"s": {"robot": {"start": [1.0, 1.0, 0.0], "goal": [3.0, 1.0]}}}})
    across = np.stack((np.linspace(2.1, 9.9, 100), np.full(100, 1.0)), 1)  # 100 nodes beyond the wall at x = 2
    nodes = np.concatenate((across, [[0.5, 1.0], [-0.5, 1.0], [12.0, 1.0]]))
    marked = near_visible_nodes(world, np.array([[1.9, 1.0]]))(nodes)
    assert np.flatnonzero(marked).tolist() == [100]  # (0.5, 1): 1.4 m off, behind 100 nearer nodes
    walled_in = near_visible_nodes(world, np.array([[1.9, 1.0]]))(nodes[[0, 1, 102]])  # all across a wall
    assert not walled_in.any()


def test_roadmap_part_with_most_marks_wins_and_no_mark_keeps_the_largest():
    """Two rooms, the left one larger: marks in both keep the part with more of them; no marks at all keep
    the largest part, with every other part counted as cut off."""
    from sfw_rl.worlds.generator import _build_roadmap

    world = parse_world({"name": "w", "bounds": [0.0, 0.0, 12.0, 4.0],
                         "walls": [{"points": [[0, 0], [12, 0], [12, 4], [0, 4]], "closed": True},
                                   {"points": [[8.0, 0.0], [8.0, 4.0]]}],
                         "scenarios": {"s": {"robot": {"start": [1.0, 1.0, 0.0], "goal": [3.0, 1.0]}}}})
    def marks(xs):
        return lambda nodes: np.isin(np.round(nodes[:, 0], 2), xs) & (np.round(nodes[:, 1], 2) == 1.75)

    largest = _build_roadmap(world, 0.5, 0.6)
    assert (largest.nodes[:, 0] < 8).all() and largest.cut_off > 0
    none = _build_roadmap(world, 0.5, 0.6, lambda nodes: np.zeros(len(nodes), dtype=bool))
    assert np.array_equal(none.nodes, largest.nodes) and none.cut_off == largest.cut_off
    right = _build_roadmap(world, 0.5, 0.6, marks([1.25, 9.25, 9.75, 10.25]))  # 1 mark left, 3 right
    assert (right.nodes[:, 0] > 8).all() and right.cut_off == len(largest.nodes)
    left = _build_roadmap(world, 0.5, 0.6, marks([9.25]))
    assert (left.nodes[:, 0] > 8).all() and left.cut_off == 0  # only the right room is marked
    tie = _build_roadmap(world, 0.5, 0.6, marks([1.25, 9.25]))
    assert np.array_equal(tie.nodes, largest.nodes)


def test_check_reports_a_start_outside_the_building_and_walls_beyond_the_bounds(tmp_path, capsys):
    """A robot start between the building's outer wall and the bounds has no path to its goal: one line, and
    the other scenario's people are still rolled out (the simulator cannot set the first one up). Walls and
    obstacles beyond the bounds are a line each too."""
    building = {"name": "b", "bounds": [-2, -2, 10, 8],
                "walls": [{"points": [[0, 0], [8, 0], [8, 6], [0, 6]], "closed": True},
                          {"points": [[9, -3], [9, 3]]}],  # runs out of the bounds at y = -3
                "obstacles": [{"circle": {"center": [9.5, 7.5], "radius": 0.8}}],
                "scenarios": {
                    "outside": {"robot": {"start": [-1.5, 3.0, 0.0], "goal": [6.0, 3.0]}},
                    "through": {"robot": {"start": [1.0, 1.0, 0.0], "goal": [7.0, 5.0]},
                                "pedestrians": [{"start": [4.0, 1.0], "waypoints": [[4.0, 7.2]], "cyclic": False}]}}}
    (tmp_path / "b.yaml").write_text(yaml.safe_dump(building))
    assert main(["check", "--no-generator", "--seconds", "12", str(tmp_path / "b.yaml")]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "b: 6 problems", out
    assert "  outside: global path: no collision-free path from (-1.5, 3.0) to (6.0, 3.0)" in out
    assert "  through: pedestrian 0: route crosses a wall" in out
    assert any(line.startswith("  through p0: stuck at (4.0, 5.36) after 12 s") for line in out), out  # rolled out
    assert ("  bounds: 1 wall or box corner(s) lie outside the bounds [-2, -2, 10, 8], e.g. (9, -3): the bounds "
            "cut the layout") in out
    assert "  bounds: 1 circle(s) reach outside the bounds, e.g. centre (9.5, 7.5) radius 0.8" in out


def test_check_reports_a_roadmap_split_by_a_narrow_door(capsys, tmp_path):
    """Two rooms joined by a 1.0 m door, which the robot passes but the roadmap's 0.6 m clearance does not:
    generated scenarios never cross it, and check says so with the setting that changes it."""
    rooms = {"name": "two_rooms", "bounds": [0, 0, 12, 6],
             "walls": [{"points": [[0, 0], [12, 0], [12, 6], [0, 6]], "closed": True},
                       {"points": [[6, 0], [6, 2.5]]}, {"points": [[6, 3.5], [6, 6]]}],
             "scenarios": {"door": {"robot": {"start": [2.0, 3.0, 0.0], "goal": [10.0, 3.0]}}}}
    (tmp_path / "two_rooms.yaml").write_text(yaml.safe_dump(rooms))
    assert main(["check", "--seconds", "1", str(tmp_path / "two_rooms.yaml")]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0] == "two_rooms: 1 problem"
    assert out[1].startswith("  scenario generator: draws in 50% of the free space the world's scenarios use: its "
                             "roadmap does not join the rest, through openings narrower than 1.2 m "
                             "(2 x scenario.generator.node_clearance"), out
    # the setting the line names, given to check: a 0.45 m clearance joins the 1.0 m door
    assert main(["check", "--seconds", "1", "--node-clearance", "0.45", str(tmp_path / "two_rooms.yaml")]) == 0
    assert capsys.readouterr().out.startswith("two_rooms: ok")


def _door_world(centre: float, width: float) -> dict:
    """Two 8 x 4 m rooms, one above the other, joined by one door in the thin wall at y = 4."""
    return {"name": "door", "bounds": [0, 0, 8, 8],
            "walls": [{"points": [[0, 0], [8, 0], [8, 8], [0, 8]], "closed": True},
                      {"points": [[0, 4], [centre - width / 2, 4]]}, {"points": [[centre + width / 2, 4], [8, 4]]}],
            "scenarios": {"through": {"robot": {"start": [1.5, 1.5, 0.0], "goal": [6.5, 6.5]}}}}


@pytest.mark.parametrize("centre", [4.0, 4.1, 4.25, 4.4])
def test_a_door_wider_than_the_clearance_joins_the_roadmap_wherever_it_lies_on_the_grid(centre):
    """A 1.4 m door keeps 0.6 m clearance only within 0.1 m of its centre, where the 0.5 m grid's edges
    pass at some positions only (at x = 4.0 none does); bridges between the grid's parts join it at every
    one, and generated scenarios then cross it."""
    from sfw_rl.worlds.generator import split_roadmap_problems

    world = parse_world(_door_world(centre, 1.4))
    gen = ScenarioGenerator(world, GeneratorConfig(holdout=[], min_path_length=3.0))
    assert gen.roadmap.cut_off == 0 and split_roadmap_problems(gen) == []
    above = gen.roadmap.nodes[:, 1] > 4
    assert 0.4 < above.mean() < 0.6  # both rooms' nodes are kept
    crossing = [s for s in gen.sample(24, seed=0) if (s.start[1] - 4) * (s.goal[1] - 4) < 0]
    assert len(crossing) >= 4


def test_bridges_keep_the_clearance_and_leave_a_connected_roadmap_as_it_was():
    """A roadmap in one part gets no bridge column (so the repository's generated sets are unchanged); a
    1.0 m door, narrower than twice the clearance, stays split: no straight edge keeps 0.6 m through it; and
    every bridge of a split one keeps the clearance along its whole length."""
    from sfw_rl.worlds.generator import _SAMPLE_STEP

    assert ScenarioGenerator(load_world("paper_train")).roadmap.neighbours.shape[1] == 8
    assert ScenarioGenerator(parse_world(_door_world(4.0, 1.0)), GeneratorConfig(holdout=[])).roadmap.cut_off > 0
    world = parse_world(_door_world(4.0, 1.4))
    rm = ScenarioGenerator(world, GeneratorConfig(holdout=[])).roadmap
    a, slot = np.nonzero(rm.neighbours[:, 8:] >= 0)
    assert len(a) > 0
    b = rm.neighbours[a, 8 + slot]
    t = np.linspace(0, 1, int(np.ceil(2.7 / _SAMPLE_STEP)) * 4)[None, :, None]
    samples = rm.nodes[a][:, None] + t * (rm.nodes[b] - rm.nodes[a])[:, None]
    assert world.clearance(samples).min() >= 0.6 - 1e-9
    assert np.allclose(rm.weights[a, 8 + slot], np.linalg.norm(rm.nodes[b] - rm.nodes[a], axis=1))
    assert (rm.neighbours[b][:, 8:] == a[:, None]).any(1).all()  # from both ends


def test_a_time_limit_shorter_than_driving_the_path_is_a_problem(capsys, tmp_path):
    """A hand-made scenario whose time limit is below the nominal drive of its global path (0.45 m/s after
    a 1 s start) times out for every method whatever the people do: validate_scenario and `worlds check` name
    it with the numbers."""
    world = parse_world(_door_world(4.25, 1.6))
    planner = GridPlanner(build_world_tensors(world), ROBOT_RADIUS)
    sc = world.scenarios["through"]
    length = Polyline(planner.plan(np.asarray(sc.start[:2]), np.asarray(sc.goal))).length
    drive = 1.0 + length / 0.45
    assert validate_scenario(world, replace(sc, time_limit=drive + 0.5), planner) == []
    (problem,) = validate_scenario(world, replace(sc, time_limit=drive - 0.5), planner)
    assert problem == (f"time_limit {drive - 0.5:g} s is shorter than driving its global path ({length:.1f} m at "
                       f"the nominal 0.45 m/s after 1 s: {drive:.0f} s)")
    d = _door_world(4.25, 1.6)
    d["scenarios"]["through"]["time_limit"] = 10
    (tmp_path / "short.yaml").write_text(yaml.safe_dump(d))
    assert main(["check", "--seconds", "1", "--no-generator", str(tmp_path / "short.yaml")]) == 1
    assert "  through: time_limit 10 s is shorter than driving its global path" in capsys.readouterr().out


def test_the_route_table_of_the_part_kept_holds_its_shortest_routes():
    """The all-pairs table is built over the kept part only (a 1.0 m door leaves the other room out): every
    entry equals a plain Dijkstra over the kept roadmap's edges, and every pair is reachable."""
    import heapq

    rm = ScenarioGenerator(parse_world(_door_world(4.0, 1.0)), GeneratorConfig(holdout=[])).roadmap
    assert rm.cut_off > 0 and rm.dist.shape == (len(rm.nodes),) * 2 and np.isfinite(rm.dist).all()
    for source in (0, len(rm.nodes) // 2, len(rm.nodes) - 1):
        best = np.full(len(rm.nodes), np.inf)
        best[source] = 0.0
        heap = [(0.0, source)]
        while heap:
            d, u = heapq.heappop(heap)
            if d > best[u]:
                continue
            for v, w in zip(rm.neighbours[u], rm.weights[u], strict=True):
                if v >= 0 and d + w < best[v]:
                    best[v] = d + w
                    heapq.heappush(heap, (d + w, int(v)))
        assert np.allclose(rm.dist[source], best, rtol=0, atol=1e-9)


def test_geometry_queries_in_chunks_give_every_point_the_same_answer(monkeypatch):
    """World.clearance and inside_solid work through bounded chunks of points (their [points, obstacles]
    temporaries took ~4 GB on a large imported map in one piece); each point's answer is the same bits."""
    from sfw_rl.sim import world as world_module

    world = load_world("paper_train")
    xy = np.random.default_rng(0).uniform(world.bounds[:2], world.bounds[2:], (37, 11, 2))
    whole, solid = world.clearance(xy), world.inside_solid(xy)
    monkeypatch.setattr(world_module, "_POINT_PAIRS", 50)  # a few points per chunk
    assert np.array_equal(world.clearance(xy), whole) and np.array_equal(world.inside_solid(xy), solid)
    assert world.clearance(xy[0, 0]).shape == () and solid.any() and not solid.all()


def test_sample_draws_in_a_world_file_of_ones_own(tmp_path, capsys):
    """`worlds sample --world` previews what scenario=layout draws in a layout (nothing held out there)."""
    (tmp_path / "door.yaml").write_text(yaml.safe_dump(_door_world(4.0, 1.4)))
    out = tmp_path / "s.png"
    assert main(["sample", "--n", "2", "--world", str(tmp_path / "door.yaml"), "--out", str(out)]) == 0
    assert out.stat().st_size > 1000 and capsys.readouterr().out.strip() == str(out)
    assert main(["sample", "--world", str(tmp_path / "none.yaml")]) == 2
    assert "none.yaml: no such world file" in capsys.readouterr().err
    tiny = {"name": "tiny", "bounds": [0, 0, 4, 3], "walls": [{"points": [[0, 0], [4, 0], [4, 3], [0, 3]],
                                                                "closed": True}],
            "scenarios": {"s": {"robot": {"start": [1.0, 1.5, 0.0], "goal": [3.0, 1.5]}}}}
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(tiny))
    assert main(["sample", "--world", str(tmp_path / "tiny.yaml")]) == 2  # no route long enough: one line
    assert capsys.readouterr().err.startswith("error: tiny: its longest roadmap route is")


def test_a_long_generated_path_gets_a_time_limit_it_can_be_driven_in():
    """time_limit_max (90 s) caps a generated limit, but a 40 m+ path takes longer than that at the nominal
    speed, and validate_scenario refuses such a limit: the cap yields to 1.25 x the nominal drive, so a long
    corridor still gets scenarios (before, every draw was refused)."""
    corridor = parse_world({"name": "corr", "bounds": [0, 0, 60, 3],
                            "walls": [{"points": [[0, 0], [60, 0], [60, 3], [0, 3]], "closed": True}],
                            "scenarios": {"s": {"robot": {"start": [1.0, 1.5, 0.0], "goal": [59.0, 1.5]}}}})
    cfg = GeneratorConfig(holdout=[], min_path_length=42.0, max_path_length=55.0, max_people=0)
    (sc,) = ScenarioGenerator(corridor, cfg).sample(1, seed=0)
    length = float(sc.description.split("Generated: ")[1].split(" m path")[0])
    assert length >= 42 and sc.time_limit >= 1.0 + 1.25 * (length - 0.05) / 0.45 > 90
    short = ScenarioGenerator(parse_world(_door_world(4.25, 1.6)), GeneratorConfig(holdout=[], min_path_length=3.0))
    assert all(20 < s.time_limit <= 90 for s in short.sample(4, seed=0))  # short paths: the capped formula
