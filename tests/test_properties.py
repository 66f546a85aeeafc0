"""Property-based invariants of simulator and planner on random worlds (hypothesis)."""

import torch
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from sfw_rl.planner.config import PlannerConfig
from sfw_rl.planner.perception import perceive
from sfw_rl.planner.sfw import SFWPlanner
from sfw_rl.sim.config import SimConfig
from sfw_rl.sim.geometry import crosses_segments
from sfw_rl.sim.maps import obstacle_distance
from sfw_rl.sim.simulator import Simulator
from sfw_rl.sim.world import WorldError, parse_world

coord = st.floats(1.0, 9.0, allow_nan=False)


@st.composite
def random_world(draw):
    """A 10 x 10 room with up to 3 random interior walls and up to 6 pedestrians."""
    walls = [{"points": [[0, 0], [10, 0], [10, 10], [0, 10]], "closed": True}]
    for _ in range(draw(st.integers(0, 3))):
        a = [draw(coord), draw(coord)]
        b = [draw(coord), draw(coord)]
        if abs(a[0] - b[0]) + abs(a[1] - b[1]) > 0.5:
            walls.append({"points": [a, b]})
    peds = []
    for _ in range(draw(st.integers(0, 6))):
        peds.append({"start": [draw(coord), draw(coord)],
                     "waypoints": [[draw(coord), draw(coord)] for _ in range(draw(st.integers(1, 3)))],
                     "speed": draw(st.floats(0.2, 1.5)),
                     "behaviour": draw(st.sampled_from(["walking", "walking", "static"]))})
    data = {"name": "random", "bounds": [0, 0, 10, 10], "walls": walls,
            "scenarios": {"s": {"robot": {"start": [draw(coord), draw(coord), draw(st.floats(-3.1, 3.1))],
                                          "goal": [draw(coord), draw(coord)]},
                                "pedestrians": peds}}}
    return data


def build(data):
    """The world and a reset simulator; drawn layouts that are no valid task (a start or goal inside a
    random wall, no global path) are rejected with ``assume``, so they count as rejections, not passes."""
    try:
        world = parse_world(data, source="random.yaml")
    except WorldError:
        world = None
    assume(world is not None)
    return world


def reset_sim(world, cfg, batch_size=2):
    try:
        sim = Simulator(world, cfg, batch_size=batch_size)
        sim.reset()
    except RuntimeError:  # no global path in this random layout
        sim = None
    assume(sim is not None)
    return sim


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(random_world(), st.lists(st.tuples(st.floats(-0.2, 1.0), st.floats(-2.0, 2.0)), min_size=1, max_size=4),
       st.sampled_from(["obstacle", "agent", "ignore"]))
def test_simulator_invariants(data, commands, mode):
    cfg = SimConfig()
    cfg.people.robot_mode = mode
    sim = reset_sim(build(data), cfg)
    for k in range(60):
        v, w = commands[k % len(commands)]
        before = sim.state.ped_pos.clone()
        st_ = sim.step(torch.tensor([[v, w], [w / 4, -v]]))
        for name in ("pose", "vel", "ped_pos", "ped_vel"):
            assert torch.isfinite(getattr(st_, name)).all(), name
        assert not crosses_segments(before, st_.ped_pos, sim.wt.segments)[st_.ped_mask].any()
        speed = torch.linalg.vector_norm(st_.ped_vel, dim=-1)
        assert (speed <= st_.ped_speed + 1e-4).all()
        assert (st_.vel[:, 0] >= -1e-6).all() and (st_.vel[:, 0] <= cfg.robot.v_max + 1e-6).all()
        assert (st_.vel[:, 1].abs() <= cfg.robot.w_max + 1e-6).all()
        clearance = obstacle_distance(st_.pose[:, :2], sim.wt.segments, sim.wt.circles)
        inside = clearance < cfg.robot.radius
        assert (~inside | st_.collided_wall).all(), "robot inside a wall but not flagged"
        ranges = sim.scan()
        assert torch.isfinite(ranges).all()
        assert (ranges >= 0).all() and (ranges <= cfg.lidar.max_range + 1e-6).all()


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_world(), st.lists(st.floats(0.0, 5.0), min_size=5, max_size=5))
def test_planner_output_within_velocity_limits(data, weights):
    sim = reset_sim(build(data), SimConfig())
    pcfg = PlannerConfig()
    planner = SFWPlanner(pcfg, sim.wt)
    for _ in range(5):
        out = planner.plan(perceive(sim, sim.scan(), pcfg), torch.tensor([weights, weights]))
        assert torch.isfinite(out.cmd).all()
        assert (out.cmd[:, 0] >= 0).all() and (out.cmd[:, 0] <= pcfg.v_max + 1e-6).all()
        assert (out.cmd[:, 1].abs() <= pcfg.w_max + 1e-6).all()
        assert torch.isfinite(out.costs).all()
        sim.step(out.cmd)
