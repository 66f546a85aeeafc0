"""Deadlocks that no weight set could resolve (issue 14): standing people on the global path, and a head-on
meeting in a narrow passage. Ten seeded runs each (one batch), under the paper's static SFW weights."""

from __future__ import annotations

import pytest
import torch

from sfw_rl.planner import PlannerConfig, SFWPlanner
from sfw_rl.sim.config import PeopleConfig, SimConfig
from sfw_rl.sim.simulator import Simulator
from sfw_rl.sim.world import parse_world
from sfw_rl.testing.closed_loop import drive

SFW = torch.tensor([1.0, 0.6, 0.8, 2.0, 2.0])
JITTER = {"start_jitter": 0.1, "start_yaw_jitter": 0.1, "goal_jitter": 0.1, "ped_jitter": 0.1}


def open_room_group() -> dict:
    """A 14 x 10 m room; four people chatting in a group of 0.6 x 0.8 m right on the straight global path."""
    return {"name": "open", "bounds": [0, 0, 14, 10],
            "walls": [{"points": [[0, 0], [14, 0], [14, 10], [0, 10]], "closed": True}],
            "scenarios": {"group": {
                "robot": {"start": [1.5, 5.0, 0.0], "goal": [12.5, 5.0]}, "time_limit": 90,
                "pedestrians": [{"start": xy, "behaviour": "static", "group": 1}
                                for xy in ([7.0, 4.6], [7.0, 5.4], [7.6, 4.7], [7.6, 5.3])],
                "randomisation": JITTER}}}


def passage() -> dict:
    """A 16 x 6 m room split by a 1.8 m wide, 8 m long passage (y 2.1 .. 3.9, x 4 .. 12); a person walks
    through it toward the robot, timed to meet it inside."""
    return {"name": "passage", "bounds": [0, 0, 16, 6],
            "walls": [{"points": [[0, 0], [16, 0], [16, 6], [0, 6]], "closed": True},
                      {"points": [[4, 0], [4, 2.1], [12, 2.1], [12, 0]]},
                      {"points": [[4, 6], [4, 3.9], [12, 3.9], [12, 6]]}],
            "scenarios": {"headon": {
                "robot": {"start": [1.5, 3.0, 0.0], "goal": [14.5, 3.0]}, "time_limit": 90,
                "pedestrians": [{"start": [14.0, 3.0], "waypoints": [[1.0, 3.0]], "cyclic": False, "speed": 0.6,
                                 "delay": 4.0}],
                "randomisation": {**JITTER, "speed_scale": [0.8, 1.2], "delay_jitter": 2.0}}}}


def _drive(world: dict, name: str, runs: int = 10, sim_cfg: SimConfig | None = None, **planner):
    sim = Simulator(parse_world(world), sim_cfg or SimConfig(), batch_size=runs, scenarios=[name])
    sim.reset()
    pl = SFWPlanner(PlannerConfig(laser_stride=5, **planner), sim.wt)
    return sim, drive(sim, pl, SFW.expand(runs, 5))


@pytest.mark.integration
def test_group_standing_on_the_path_is_passed():
    """Before: every planner stopped in front of the group (the path runs through it and C_d pulls back
    to it). Now the progress checker fails after 10 s, the recovery's retry re-plans the global path
    around what the laser sees, and the robot walks around the group."""
    _, res = _drive(open_room_group(), "group")
    ok = res.success & ~res.collided_person & ~res.collided_wall
    assert int(ok.sum()) >= 9, res
    assert (res.recoveries[ok] >= 1).all()  # it was the recovery that resolved it


@pytest.mark.xfail(strict=True, reason="the paper's stack and the default people: its recovery only waits, and the "
                   "summed wall repulsion centres the person; docs/planner.md 'Head-on in a narrow passage'")
@pytest.mark.integration
def test_head_on_in_a_narrow_passage_resolves():
    sim, res = _drive(passage(), "headon")
    person_out = sim.state.ped_pos[:, 0, 0] < 4.0  # the person left the passage at its west end
    assert int((res.success & person_out).sum()) >= 9, res


@pytest.mark.integration
@pytest.mark.parametrize(("obstacle_mode", "min_gap"), [("nearest", 0.04), ("mean", 0.1)])
def test_head_on_in_a_narrow_passage_resolves_when_the_robot_gives_way(obstacle_mode, min_gap):
    """With ``planner.give_way`` the recovery pulls the robot over to the passage's right wall before it
    waits, leaving 0.9 m beside it, and the person squeezes by when their wall repulsion lets the robot's
    push move them aside: ``nearest`` (each person feels only the closest obstacle, a wall or the robot:
    HuNavSim's pedestrians; measured gaps 0.05-0.08 m, where the two are equally near) or ``mean`` (the
    walls' force divided by the world's segment count, 10 here: gaps 0.20-0.21 m). Neither give-way nor
    those people alone resolves it (the test above; give-way with summed walls: 2 of 10; ``nearest``
    without give-way: 0 of 10; docs/planner.md)."""
    sim, res = _drive(passage(), "headon", sim_cfg=SimConfig(people=PeopleConfig(obstacle_mode=obstacle_mode)),
                      give_way=True)
    person_out = sim.state.ped_pos[:, 0, 0] < 4.0
    ok = res.success & person_out & ~res.collided_person & ~res.collided_wall
    assert int(ok.sum()) >= 9, res
    assert (res.recoveries[ok] >= 1).all() and (res.min_person_gap[ok] > min_gap).all()
