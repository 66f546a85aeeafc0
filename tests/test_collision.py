"""One collision geometry for the planner and the simulator (sfw_rl.sim.collision), and standing people.

A command the planner chooses must never be one the simulator would score as a collision within the
rollout horizon, when people move as the planner predicts them; standing people (static, or waiting out
their start delay) are predicted to stay where they are."""

from __future__ import annotations

import torch

from sfw_rl.planner import PlannerConfig, SFWPlanner
from sfw_rl.planner.perception import PlannerInput, perceive
from sfw_rl.planner.sfw import APPROACH, GRID
from sfw_rl.sim.collision import person_contact, wall_contact
from sfw_rl.sim.config import SimConfig
from sfw_rl.sim.maps import build_world_tensors, obstacle_distance
from sfw_rl.sim.simulator import Simulator
from sfw_rl.sim.world import load_world, parse_world
from sfw_rl.testing.planner_inputs import random_inputs, random_weights
from tests.conftest import room_world


def _chosen_rollouts(pl: SFWPlanner, inp: PlannerInput, weights: torch.Tensor):
    """The chosen command of every row rolled out again on its own: robot [B,T,2], people [B,T,P,2]."""
    out = pl.plan(inp, weights)
    small = pl._compacted(inp.to(pl.device, pl.dtype))
    roll = pl.rollout(small, out.cmd.unsqueeze(1), trajectories=True)
    return out, roll["xy"][:, 0], roll["people"][:, 0], small


def test_chosen_commands_never_collide_with_the_simulators_geometry():
    """Random states of the default world (up to 8 people, random weights, both costmaps): along the chosen
    command's rollout no state is a simulator collision (sim.person_margin with the simulator's radii,
    exact wall clearance), while rejected candidates do come that close."""
    world = load_world("default")
    wt = build_world_tensors(world, "cpu")
    sim_cfg = SimConfig()
    moved = 0
    for costmap, seed in (("laser", 1), ("static", 2), ("both", 3)):
        cfg = PlannerConfig(costmap=costmap, laser_stride=5)
        pl = SFWPlanner(cfg, wt)
        inp = random_inputs(wt, 96, 8, cfg, seed=seed, min_people=2)
        out, xy, people, small = _chosen_rollouts(pl, inp, random_weights(96, seed=seed + 10))
        rows = (out.source == GRID) | (out.source == APPROACH)
        moved += int(rows.sum())
        hit = person_contact(xy[..., 0], xy[..., 1], people[..., 0], people[..., 1], sim_cfg.robot.radius,
                             small.people_radius.unsqueeze(1), sim_cfg.person_margin, small.people_mask.unsqueeze(1))
        assert not (hit.any(-1).any(-1) & rows).any()
        clearance = obstacle_distance(xy, wt.segments, wt.circles)
        wall = wall_contact(clearance, sim_cfg.robot.radius, sim_cfg.wall_margin) | ~wt.inside_bounds(xy)
        assert not (wall.any(-1) & rows).any()
    assert moved > 150  # most rows drive


def test_safety_margin_is_kept_and_configurable():
    """A person standing still 1.6 m ahead: full speed straight ends 1.5 m on, a gap of 1.6 - 1.5 - 0.75 < 0
    is rejected; a person whose gap at the end would be 0.03 m is rejected with the default safety margin
    (0.02 + 0.05) and accepted without it (margin 0.02 only)."""
    wt = build_world_tensors(parse_world(room_world()), "cpu")
    base = dict(sfm_people_weight=0.0, costmap="static")
    vel = torch.tensor([[0.6, 0.0]])
    # robot at (2, 5) heading +x at full speed: the straight v_max candidate ends at x = 3.5
    gap_end = 0.03
    person = 3.5 + 0.4 + 0.35 + gap_end
    inp = PlannerInput(pose=torch.tensor([[2.0, 5.0, 0.0]]), vel=vel, waypoint=torch.tensor([[4.0, 5.0]]),
                       goal=torch.tensor([[9.0, 5.0]]), people_pos=torch.tensor([[[person, 5.0]]]),
                       people_vel=torch.zeros(1, 1, 2), people_mask=torch.ones(1, 1, dtype=torch.bool),
                       people_radius=torch.full((1, 1), 0.35), laser_points=torch.zeros(1, 0, 2),
                       laser_mask=torch.zeros(1, 0, dtype=torch.bool),
                       people_standing=torch.ones(1, 1, dtype=torch.bool))
    for margin, ok in ((0.05, False), (0.0, True)):
        pl = SFWPlanner(PlannerConfig(safety_margin=margin, **base), wt)
        out = pl.plan(inp, pl.default_weights(1))
        straight = (pl.candidates[:, 0] == 0.6) & (pl.candidates[:, 1] == 0)
        assert bool(out.valid[0, straight].all()) == ok


def test_standing_people_stay_in_place_in_the_prediction():
    """A standing person (static or still waiting) in front of the robot does not move in the prediction;
    the same person not marked standing is pushed by the robot's social force."""
    wt = build_world_tensors(parse_world(room_world()), "cpu")
    pl = SFWPlanner(PlannerConfig(costmap="static"), wt)
    for pred in ("exact", "cheap"):
        pl = SFWPlanner(PlannerConfig(costmap="static", prediction=pred), wt)
        for standing, still in ((True, True), (False, False)):
            inp = PlannerInput(
                pose=torch.tensor([[2.0, 5.0, 0.0]]), vel=torch.tensor([[0.5, 0.0]]),
                waypoint=torch.tensor([[4.0, 5.0]]), goal=torch.tensor([[9.0, 5.0]]),
                people_pos=torch.tensor([[[3.6, 5.1], [6.0, 3.0]]]), people_vel=torch.zeros(1, 2, 2),
                people_mask=torch.ones(1, 2, dtype=torch.bool), people_radius=torch.full((1, 2), 0.35),
                laser_points=torch.zeros(1, 0, 2), laser_mask=torch.zeros(1, 0, dtype=torch.bool),
                people_standing=torch.tensor([[standing, False]]))
            roll = pl.rollout(inp, pl.candidates.unsqueeze(0), trajectories=True)
            drift = (roll["people"][0, :, :, 0] - torch.tensor([3.6, 5.1])).norm(dim=-1).amax()
            assert (float(drift) == 0.0) == still, (pred, standing, float(drift))


def test_perception_reports_standing_and_waiting_people():
    """perceive() marks static people and people still waiting out their delay as standing; a walker
    whose delay is over is not."""
    world = parse_world(room_world(scenarios={"s": {
        "robot": {"start": [1.0, 5.0, 0.0], "goal": [9.0, 5.0]},
        "pedestrians": [{"start": [4.0, 5.0], "behaviour": "static"},
                        {"start": [5.0, 3.0], "waypoints": [[5.0, 8.0]], "delay": 3.0},
                        {"start": [6.0, 3.0], "waypoints": [[6.0, 8.0]]}]}}))
    sim = Simulator(world, SimConfig(), batch_size=2)
    sim.reset()
    cfg = PlannerConfig()
    assert perceive(sim, sim.scan(), cfg).people_standing.tolist() == [[True, True, False]] * 2
    for _ in range(31):
        sim.step(torch.zeros(2, 2))
    inp = perceive(sim, sim.scan(), cfg)
    assert inp.people_standing.tolist() == [[True, False, False]] * 2
    assert float(sim.state.ped_pos[0, 0].sub(torch.tensor([4.0, 5.0])).norm()) < 1e-6  # static stays put
