"""Simulator behaviour: LiDAR geometry, batching, determinism, walls, collisions, paths, resets."""

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from sfw_rl.config import register
from sfw_rl.sim import lidar
from sfw_rl.sim.config import SimConfig
from sfw_rl.sim.geometry import crosses_segments, ray_circles, ray_segments
from sfw_rl.sim.maps import build_world_tensors
from sfw_rl.sim.simulator import Simulator
from sfw_rl.sim.world import load_world, parse_world
from tests.conftest import room_world


def test_lidar_wall_ahead_circle_off_axis_and_out_of_range():
    seg = torch.tensor([[2.0, -5.0, 2.0, 5.0]])
    circles = torch.tensor([[0.0, 1.5, 0.5]])
    angles = torch.tensor([0.0, math.pi / 2, math.pi, math.pi / 4])
    pose = torch.zeros(1, 3)
    empty = torch.zeros(1, 0, 2)
    r = lidar.scan(pose, seg, circles, empty, torch.zeros(1, 0), torch.zeros(1, 0, dtype=torch.bool), angles, 3.0)
    assert r[0, 0].item() == pytest.approx(2.0, abs=1e-5)  # wall ahead
    assert r[0, 1].item() == pytest.approx(1.0, abs=1e-5)  # circle straight up: 1.5 - 0.5
    assert r[0, 2].item() == pytest.approx(3.0)  # nothing behind: max range
    assert r[0, 3].item() == pytest.approx(2.0 * math.sqrt(2), abs=1e-5)  # wall at 45 degrees


def test_lidar_circle_off_axis_chord():
    # circle centre (2, 0.3), radius 0.5: a ray along +x hits at 2 - sqrt(0.25 - 0.09) = 1.6
    r = lidar.scan(torch.zeros(1, 3), torch.zeros(0, 4), torch.zeros(0, 3), torch.tensor([[[2.0, 0.3]]]),
                   torch.tensor([[0.5]]), torch.ones(1, 1, dtype=torch.bool), torch.tensor([0.0]), 3.0)
    assert r.item() == pytest.approx(1.6, abs=1e-5)


def test_lidar_sectors_min_pool():
    ranges = torch.arange(360.0).view(1, 360)
    s = lidar.sectors(ranges, 36)
    assert s.shape == (1, 36) and s[0, 0] == 0 and s[0, 1] == 10


def _cast_against_everything(pose, segments, circles, ppos, prad, pmask, angles, max_range):
    """The scan without culling: every beam against every wall, pillar and person."""
    a = pose[:, 2:3] + angles
    d = torch.stack((torch.cos(a), torch.sin(a)), dim=-1)
    o = pose[:, :2]
    r = ray_segments(o, d, segments, max_range)
    if circles.shape[0]:
        r = torch.minimum(r, ray_circles(o, d, circles, None, max_range))
    ped = torch.cat((ppos, prad.unsqueeze(-1)), dim=-1)
    return torch.minimum(r, ray_circles(o, d, ped, pmask, max_range))


@pytest.mark.parametrize("world", ["paper_train", "paper_test", "default"])
def test_scan_cast_only_against_what_is_in_reach_reads_the_same_ranges(world):
    """The culled scan (each row casts against the walls and circles within its reach) equals casting
    against everything bit for bit, at poses across the map, with people in, at and beyond the reach."""
    wt = build_world_tensors(load_world(world))
    g = torch.Generator().manual_seed(7)
    ends = wt.segments.view(-1, 2)
    lo, hi = ends.amin(0) - 1.0, ends.amax(0) + 1.0
    angles = lidar.beam_angles(360)
    cut = 0
    for b, crowded in ((1, True), (16, True), (200, True), (16, False), (200, False)):
        pose = torch.cat((lo + (hi - lo) * torch.rand(b, 2, generator=g),
                          2 * math.pi * torch.rand(b, 1, generator=g) - math.pi), -1)
        # people in every direction, inside, across and beyond the 3 m reach: all 8 at 0-4.5 m (crowded:
        # every slot cast), or 3 at 0-3.5 m and 5 at 3.5-8 m (the far ones left out)
        bearing = 2 * math.pi * torch.rand(b, 8, generator=g)
        dist = 4.5 * torch.rand(b, 8, generator=g) if crowded else \
            torch.cat((3.5 * torch.rand(b, 3, generator=g), 3.5 + 4.5 * torch.rand(b, 5, generator=g)), -1)
        ppos = pose[:, None, :2] + dist.unsqueeze(-1) * torch.stack((bearing.cos(), bearing.sin()), -1)
        prad = 0.2 + 0.2 * torch.rand(b, 8, generator=g)
        pmask = torch.rand(b, 8, generator=g) < 0.75
        args = (pose, wt.segments, wt.circles, ppos, prad, pmask, angles, 3.0)
        culled, full = lidar.scan(*args), _cast_against_everything(*args)
        assert torch.equal(culled, full)
        people = lidar.circles_in_reach(pose[:, :2], torch.cat((ppos, prad.unsqueeze(-1)), -1), pmask, 3.05)
        cut += people is None or people[0].shape[1] < 8
        assert (full < 3.0).any() and (full == 3.0).any()  # hits and misses both exercised
    assert cut >= 2  # the people were cut to those in reach at least in the sparse cases
    walls = lidar.segments_in_reach(pose[:, :2], wt.segments, 3.05)
    assert walls.dim() == 2 or walls.shape[1] < wt.segments.shape[0]  # culling did cut, where it applies
    if world == "paper_train":  # 28 walls: the one world here big enough for the walls to be cut
        assert walls.dim() == 3
    assert lidar.circles_in_reach(torch.tensor([[100.0, 100.0]]), wt.circles, None, 3.05) is None \
        or wt.circles.shape[0] == 0


def _run(sim, steps, cmd):
    for _ in range(steps):
        sim.step(cmd)
    return sim.state


def test_batched_rows_equal_single_rows():
    w = load_world("default")
    names = list(w.scenarios)
    cfg = SimConfig()
    batched = Simulator(w, cfg, batch_size=len(names))
    batched.reset(scenario=torch.arange(len(names)))
    _zero_jitter(batched)
    cmd = torch.tensor([[0.4, 0.1]]).expand(len(names), 2)
    st = _run(batched, 60, cmd)
    for i in range(len(names)):
        single = Simulator(w, SimConfig(), batch_size=1)
        single.reset(scenario=torch.tensor([i]))
        _copy_row(single, batched_initial[i])
        s1 = _run(single, 60, cmd[:1])
        torch.testing.assert_close(s1.pose[0], st.pose[i], atol=1e-5, rtol=0)
        torch.testing.assert_close(s1.ped_pos[0], st.ped_pos[i], atol=1e-5, rtol=0)
        assert bool(s1.collided[0]) == bool(st.collided[i])


batched_initial: list = []


def _zero_jitter(sim):
    """Record each row's initial state so single-row sims can start from the very same one."""
    batched_initial.clear()
    for i in range(sim.batch_size):
        batched_initial.append({k: v[i : i + 1].clone() for k, v in vars(sim.state).items()})


def _copy_row(sim, row):
    for k, v in row.items():
        setattr(sim.state, k, v.clone())


def test_same_seed_same_result_and_different_seed_differs():
    w = load_world("default")

    def run(seed):
        sim = Simulator(w, SimConfig(seed=seed), batch_size=8)
        sim.reset()
        return _run(sim, 30, torch.tensor([[0.5, 0.2]]).expand(8, 2)).ped_pos.clone()

    a, b, c = run(3), run(3), run(4)
    assert torch.equal(a, b)
    assert not torch.equal(a, c)


def _ped_world(ped, robot_start=(1.0, 1.0, 0.0), goal=(1.0, 9.0), walls_extra=()):
    data = room_world(scenarios={"s": {"robot": {"start": list(robot_start), "goal": list(goal)},
                                       "pedestrians": [ped]}})
    data["walls"].extend(walls_extra)
    return parse_world(data)


def test_pedestrian_pushed_toward_wall_stays_on_its_side():
    # a thin wall at x = 5; the pedestrian's waypoint lies behind it, so the goal force pushes into it
    wall = {"points": [[5.0, 0.5], [5.0, 9.5]]}
    w = _ped_world({"start": [4.0, 5.0], "waypoints": [[6.0, 5.0]], "speed": 1.5}, walls_extra=[wall])
    sim = Simulator(w, SimConfig(), batch_size=1)
    sim.reset()
    for _ in range(1000):
        before = sim.state.ped_pos.clone()
        sim.step(torch.zeros(1, 2))
        sim.state.collided_wall[:] = False  # keep the row active: only the pedestrian matters here
        sim.state.timed_out[:] = False
        assert not crosses_segments(before, sim.state.ped_pos, sim.wt.segments).any()
        assert torch.isfinite(sim.state.ped_pos).all()
    assert sim.state.ped_pos[0, 0, 0] < 5.0


def test_robot_driven_into_wall_is_flagged():
    w = parse_world(room_world())
    sim = Simulator(w, SimConfig(), batch_size=1)
    sim.reset()
    sim.state.pose[:] = torch.tensor([5.0, 3.0, 0.0])
    st = _run(sim, 200, torch.tensor([[0.6, 0.0]]))
    assert st.collided_wall.item() and not st.reached.item()
    assert st.pose[0, 0] > 10.0 - 0.4 - 0.1  # stopped at the wall, not far beyond


def test_robot_driven_into_person_is_flagged():
    w = _ped_world({"start": [4.0, 5.0], "behaviour": "static"}, robot_start=(1.0, 5.0, 0.0), goal=(9.0, 5.0))
    sim = Simulator(w, SimConfig(), batch_size=1)
    sim.reset()
    st = _run(sim, 100, torch.tensor([[0.6, 0.0]]))
    assert st.collided_person.item() and not st.collided_wall.item()
    assert st.pose[0, 0] < 4.0 - 0.7


def test_global_paths_are_shared_by_planners_of_the_same_grid_only(monkeypatch):
    """A fresh simulator of the same world reuses the A* paths another one planned (an evaluation builds
    fresh envs every time); a different grid (here a larger robot radius) plans its own."""
    from sfw_rl.sim import path as path_mod

    searches = []
    astar = path_mod.GridPlanner._astar
    monkeypatch.setattr(path_mod, "_PATHS", type(path_mod._PATHS)())
    monkeypatch.setattr(path_mod.GridPlanner, "_astar",
                        lambda self, *a, **k: searches.append(1) or astar(self, *a, **k))
    wt = build_world_tensors(load_world("default"))
    start, goal = np.array([1.0, 1.2]), np.array([11.0, 1.2])  # the crossing scenario's
    first = path_mod.GridPlanner(wt, 0.4).plan(start, goal)
    again = path_mod.GridPlanner(wt, 0.4).plan(start, goal)
    assert len(searches) == 1 and np.array_equal(first, again)
    wider = path_mod.GridPlanner(wt, 0.6)
    assert wider.grid_key != path_mod.GridPlanner(wt, 0.4).grid_key
    wider.plan(start, goal)
    assert len(searches) == 2


def test_global_path_avoids_walls_and_reaches_goal_on_default_world():
    w = load_world("default")
    sim = Simulator(w, SimConfig(), batch_size=len(w.scenarios))
    sim.reset(scenario=torch.arange(len(w.scenarios)))
    for i, path in enumerate(sim.global_paths()):
        assert np.allclose(path[0], sim.state.pose[i, :2].numpy(), atol=1e-5)
        assert np.allclose(path[-1], sim.state.goal[i].numpy(), atol=1e-5)
        assert (w.clearance(path) >= 0.4).all()
        dense = np.concatenate([np.linspace(a, b, 5) for a, b in zip(path[:-1], path[1:], strict=True)])
        assert (w.clearance(dense) >= 0.4 - 0.08).all()


def test_partial_reset_leaves_other_rows_untouched():
    w = load_world("default")
    sim = Simulator(w, SimConfig(), batch_size=4)
    sim.reset()
    _run(sim, 20, torch.tensor([[0.3, 0.1]]).expand(4, 2))
    before = sim.state.clone()
    mask = torch.tensor([False, True, False, True])
    sim.reset(mask=mask)
    after = sim.state
    for name, v in vars(before).items():
        if name == "path":
            n = v.shape[1]
            assert torch.equal(after.path[~mask, :n], v[~mask])
            continue
        assert torch.equal(getattr(after, name)[~mask], v[~mask]), name
    assert (after.t[mask] == 0).all() and (after.t[~mask] > 0).all()


def test_done_rows_freeze_until_reset():
    w = parse_world(room_world())
    sim = Simulator(w, SimConfig(), batch_size=1)
    sim.reset()
    sim.state.pose[:] = torch.tensor([9.0, 5.0, 0.0])
    st = _run(sim, 50, torch.tensor([[0.6, 0.0]]))
    frozen = st.pose.clone()
    _run(sim, 5, torch.tensor([[0.6, 0.0]]))
    assert torch.equal(sim.state.pose, frozen)


def test_goal_reached_and_timeout_flags():
    w = parse_world(room_world(scenarios={"s": {"robot": {"start": [1, 5, 0], "goal": [2.5, 5]}, "time_limit": 5}}))
    sim = Simulator(w, SimConfig(), batch_size=2)
    sim.reset()
    cmd = torch.tensor([[0.6, 0.0], [0.0, 0.0]])
    st = _run(sim, 60, cmd)
    assert st.reached[0] and not st.timed_out[0]
    assert st.timed_out[1] and not st.reached[1]


def test_robot_modes_change_pedestrian_reaction():
    ped = {"start": [5.0, 5.0], "waypoints": [[1.0, 5.0]], "speed": 0.6, "cyclic": False}
    w = _ped_world(ped, robot_start=(3.0, 5.0, 0.0), goal=(9.0, 9.0))
    end = {}
    for mode in ("obstacle", "agent", "ignore"):
        cfg = SimConfig()
        cfg.people.robot_mode = mode
        sim = Simulator(w, cfg, batch_size=1)
        sim.reset()
        sim.state.pose[:] = torch.tensor([3.0, 5.05, 0.0])
        for _ in range(20):
            sim.step(torch.zeros(1, 2))
        end[mode] = sim.state.ped_pos[0, 0].clone()
    assert not torch.allclose(end["obstacle"], end["ignore"])
    assert not torch.allclose(end["agent"], end["ignore"])


def _robot_push_on_pedestrian(mode: str) -> torch.Tensor:
    """Force on one pedestrian in ``mode`` minus the same force with the robot ignored (goal, walls, others
    unchanged): the robot's own push. Reference geometry: robot at p, world velocity (0.5, 0); the pedestrian
    at p + (2, 0.3) walking (-1, 0), toward the robot."""
    ped = {"start": [12.0, 10.3], "waypoints": [[2.0, 10.3]], "speed": 1.0}
    w = parse_world(room_world(size=20.0, scenarios={"s": {"robot": {"start": [10.0, 10.0, 0.0], "goal": [18, 10]},
                                                            "pedestrians": [ped]}}))
    forces = {}
    for m in (mode, "ignore"):
        cfg = SimConfig()
        cfg.people.robot_mode = m
        sim = Simulator(w, cfg, batch_size=1)
        sim.reset()
        st = sim.state
        st.pose[:] = torch.tensor([10.0, 10.0, 0.0])
        st.vel[:] = torch.tensor([0.5, 0.0])
        st.ped_pos[0, 0] = torch.tensor([12.0, 10.3])
        st.ped_vel[0, 0] = torch.tensor([-1.0, 0.0])
        forces[m] = sim.pedestrian_forces(st)[0, 0]
    return forces[mode] - forces["ignore"]


def test_robot_as_agent_pushes_people_away_with_the_reference_force():
    push = _robot_push_on_pedestrian("agent")
    # reference vector (Moussaid 2009 with lightsfm constants, A = 2.1): the robot's force on the pedestrian
    # is the negation of the pedestrian's force on the robot with side preference 0.005, (-0.36882, -0.45638)
    assert push.tolist() == pytest.approx([0.36882, 0.45638], abs=1e-4)
    away = torch.tensor([2.0, 0.3])
    assert torch.dot(push, away).item() > 0.0  # away from the robot, never toward it


def test_robot_as_obstacle_pushes_people_away():
    push = _robot_push_on_pedestrian("obstacle")
    # obstacle force from the nearest point of the robot's 0.4 m disc: w_o exp(-d / sigma) along (p - o) / |p - o|
    centre = math.hypot(2.0, 0.3)
    d = centre - 0.4 - 0.35
    expected = 10.0 * math.exp(-d / 0.2)
    assert push.norm().item() == pytest.approx(expected, rel=1e-3)
    assert push.tolist() == pytest.approx([expected * 2.0 / centre, expected * 0.3 / centre], rel=1e-3)


def _obstacle_push(obstacle_mode: str, robot_y: float) -> torch.Tensor:
    """The robot's share of the force on a person standing 0.6 m from a room's south wall, the robot
    straight north of them at ``robot_y``: force with ``robot_mode: obstacle`` minus force with the robot
    ignored, under the people's ``obstacle_mode``."""
    ped = {"start": [12.0, 0.6], "waypoints": [[2.0, 0.6]], "speed": 0.6}
    w = parse_world(room_world(size=20.0, scenarios={"s": {"robot": {"start": [12.0, robot_y, 0.0],
                                                                      "goal": [18, 10]}, "pedestrians": [ped]}}))
    forces = {}
    for m in ("obstacle", "ignore"):
        cfg = SimConfig()
        cfg.people.robot_mode, cfg.people.obstacle_mode = m, obstacle_mode
        sim = Simulator(w, cfg, batch_size=1)
        sim.reset()
        st = sim.state
        st.pose[:] = torch.tensor([12.0, robot_y, math.pi / 2])
        st.ped_pos[0, 0] = torch.tensor([12.0, 0.6])
        st.ped_vel[0, 0] = 0.0
        forces[m] = sim.pedestrian_forces(st)[0, 0]
    return forces["obstacle"] - forces["ignore"]


def test_nearest_obstacle_rule_lets_people_feel_one_obstacle_wall_or_robot():
    """``obstacle_mode: nearest``: each person feels only the closest obstacle, a wall or the robot's disc
    (HuNavSim's one closest obstacle point per pedestrian); ``sum`` adds the robot's push to the walls'."""
    wall = 10.0 * math.exp((0.35 - 0.6) / 0.2)  # the south wall at 0.6 m, pushing north
    near_robot = 10.0 * math.exp((0.35 - (1.3 - 0.6 - 0.4)) / 0.2)  # the robot's disc 0.3 m north, pushing south
    # robot disc 0.8 m away, the wall 0.6 m: the wall is the nearest obstacle and the robot adds nothing
    assert _obstacle_push("nearest", 1.8).tolist() == pytest.approx([0.0, 0.0], abs=1e-5)
    # robot disc 0.3 m away: the robot replaces the wall
    assert _obstacle_push("nearest", 1.3).tolist() == pytest.approx([0.0, -near_robot - wall], rel=1e-4)
    assert _obstacle_push("sum", 1.3).tolist() == pytest.approx([0.0, -near_robot], rel=1e-4)
    far = 10.0 * math.exp((0.35 - 0.8) / 0.2)
    assert _obstacle_push("sum", 1.8).tolist() == pytest.approx([0.0, -far], rel=1e-4)


def test_robot_as_agent_keeps_an_approaching_person_farther_away():
    ped = {"start": [5.0, 5.0], "waypoints": [[1.0, 5.0]], "speed": 0.6, "cyclic": False}
    w = _ped_world(ped, robot_start=(3.0, 5.0, 0.0), goal=(9.0, 9.0))
    gap = {}
    for mode in ("agent", "ignore"):
        cfg = SimConfig()
        cfg.people.robot_mode = mode
        sim = Simulator(w, cfg, batch_size=1)
        sim.reset()
        sim.state.pose[:] = torch.tensor([3.0, 5.05, 0.0])
        closest = math.inf
        for _ in range(20):
            sim.step(torch.zeros(1, 2))
            closest = min(closest, torch.linalg.vector_norm(sim.state.ped_pos[0, 0] - sim.state.pose[0, :2]).item())
        gap[mode] = closest
    assert gap["agent"] > gap["ignore"] + 0.05


def test_bad_sim_config_is_refused():
    cfg = SimConfig(dt=-0.1)
    with pytest.raises(ValueError, match=r"sim.dt: must be > 0"):
        Simulator(parse_world(room_world()), cfg)


def test_sim_hunav_config_composes_to_the_default_with_nearest_obstacles():
    """``sim=hunav`` holds only what differs from sim/default: the people's one-closest-obstacle rule."""
    conf = Path(__file__).resolve().parents[1] / "conf"
    register()
    with initialize_config_dir(str(conf), version_base="1.3"):
        default = OmegaConf.to_object(compose("train").sim)
        hunav = OmegaConf.to_object(compose("train", overrides=["sim=hunav"]).sim)
    assert hunav.people.obstacle_mode == "nearest" and default.people.obstacle_mode == "sum"
    hunav.people.obstacle_mode = "sum"
    assert hunav == default
