"""SFW planner: config, candidate grid, costmap, decision rules, perception, closed loop (SFW vs DWA)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from sfw_rl.config import register
from sfw_rl.planner import (
    AT_GOAL,
    BLOCKED,
    GRID,
    PlannerConfig,
    PlannerInput,
    SFWPlanner,
    candidate_grid,
    perceive,
)
from sfw_rl.planner.sfw import APPROACH, costmap_from_distance
from sfw_rl.sim.config import SimConfig
from sfw_rl.sim.maps import build_world_tensors
from sfw_rl.sim.simulator import Simulator
from sfw_rl.sim.world import load_world, parse_world
from sfw_rl.testing.closed_loop import control_hold, drive
from sfw_rl.testing.planner_inputs import random_inputs, random_weights

CONF = Path(__file__).resolve().parents[1] / "conf" / "planner"

ROOM = {
    "name": "room",
    "bounds": [0, 0, 10, 6],
    "walls": [{"points": [[0, 0], [10, 0], [10, 6], [0, 6]], "closed": True}],
    "scenarios": {
        "empty": {"robot": {"start": [1.0, 3.0, 0.0], "goal": [9.0, 3.0]}, "time_limit": 40},
        "headon": {"robot": {"start": [1.0, 3.0, 0.0], "goal": [9.0, 3.0]}, "time_limit": 40,
                   "pedestrians": [{"start": [9.0, 3.05], "waypoints": [[0.5, 3.05]], "cyclic": False,
                                    "speed": 0.5}]},
    },
}


@pytest.fixture(scope="module")
def room():
    return parse_world(ROOM)


@pytest.fixture(scope="module")
def default_wt():
    return build_world_tensors(load_world("default"), "cpu")


def _input(pose, vel=(0.0, 0.0), waypoint=None, goal=None, people=(), points=()) -> PlannerInput:
    """A one-row input; people as (x, y, vx, vy)."""
    f = torch.float32
    x, y, th = pose
    wp = waypoint or (x + 2 * math.cos(th), y + 2 * math.sin(th))
    people = list(people) or [(0.0, 0.0, 0.0, 0.0)]
    seen = [bool(p != (0.0, 0.0, 0.0, 0.0)) for p in people]
    pts = list(points) or [(0.0, 0.0)]
    return PlannerInput(
        pose=torch.tensor([pose], dtype=f), vel=torch.tensor([vel], dtype=f),
        waypoint=torch.tensor([wp], dtype=f),
        goal=torch.tensor([goal or (x + 8 * math.cos(th), y + 8 * math.sin(th))], dtype=f),
        people_pos=torch.tensor([[p[:2] for p in people]], dtype=f),
        people_vel=torch.tensor([[p[2:] for p in people]], dtype=f), people_mask=torch.tensor([seen]),
        people_radius=torch.full((1, len(people)), 0.35), laser_points=torch.tensor([pts], dtype=f),
        laser_mask=torch.tensor([[bool(points)] * len(pts)]))


# ---------------------------------------------------------------------- config


def test_config_validation_names_the_field():
    PlannerConfig().validate()
    cases = [({"sim_time": 0.0}, "planner.sim_time"), ({"prediction": "magic"}, "planner.prediction"),
             ({"n_w": 4}, "planner.n_w"), ({"weights": [1, 1, 1, 1]}, "planner.weights"),
             ({"weights": [1, 1, 1, 1, -1]}, "planner.weights"), ({"v_min": 1.0}, "planner.v_min"),
             ({"inflation_radius": 0.3}, "planner.inflation_radius"),
             ({"inflation_radius": 0.6}, "planner.inflation_radius"),  # 12 cells: beyond the laser costmap's kernel
             ({"costmap_resolution": 0.04}, "planner.inflation_radius"),
             ({"laser_stride": 0}, "planner.laser_stride"),
             ({"obstacle_mode": "max"}, "planner.obstacle_mode"), ({"group_rows": -1}, "planner.group_rows"),
             ({"group_rows": 2.5}, "planner.group_rows")]
    for kw, field in cases:
        with pytest.raises(ValueError, match=field):
            replace(PlannerConfig(), **kw).validate()
    replace(PlannerConfig(), inflation_radius=0.6, costmap="static").validate()  # the static map has no such limit


def test_yaml_configs_match_schema():
    """Defaults live in the schema: sfw.yaml holds nothing (the SFW planner is the default), dwa.yaml only
    what differs (name and the social weight 0) and composes to sfw otherwise."""
    assert len(OmegaConf.load(CONF / "sfw.yaml")) == 0
    assert set(OmegaConf.load(CONF / "dwa.yaml")) == {"defaults", "name", "weights"}
    register()
    composed = {}
    with initialize_config_dir(str(CONF.parent), version_base="1.3"):
        for name in ("sfw", "dwa"):
            cfg = compose("train", overrides=[f"planner={name}"])
            obj: PlannerConfig = OmegaConf.to_object(cfg).planner
            obj.validate()
            composed[name] = obj
    sfw, dwa = composed["sfw"], composed["dwa"]
    assert (sfw.name, sfw.weights) == ("sfw", [1.0, 0.6, 0.8, 2.0, 2.0])
    assert (dwa.name, dwa.weights) == ("dwa", [1.0, 0.6, 0.8, 2.0, 0.0])
    assert replace(dwa, name="sfw", weights=sfw.weights) == sfw
    assert sfw == replace(PlannerConfig(), device="cpu")


def test_candidate_grid():
    c = candidate_grid(PlannerConfig())
    assert c.shape == (44, 2)
    assert not ((c[:, 0] == 0) & (c[:, 1] == 0)).any()
    assert torch.allclose(torch.unique(c[:, 0]), torch.tensor([0.0, 0.15, 0.3, 0.45, 0.6]))
    assert torch.allclose(torch.unique(c[:, 1]), torch.linspace(-1.5, 1.5, 9))
    assert candidate_grid(replace(PlannerConfig(), n_v=7, n_w=11)).shape == (7 * 11 - 1, 2)


def test_costmap_formula():
    d = torch.tensor([0.0, 0.39, 0.4, 0.41, 0.5, 0.55, 0.56, 2.0])
    c = costmap_from_distance(d, 0.4, 0.55, 3.0)
    assert torch.isinf(c[:3]).all()  # lethal inside (and on) the inscribed radius
    assert c[3].item() == pytest.approx(252 * math.exp(-3 * 0.01) / 255)
    assert c[5].item() == pytest.approx(252 * math.exp(-3 * 0.15) / 255)
    assert (c[6:] == 0).all()


def test_weights_are_validated(default_wt):
    pl = SFWPlanner(PlannerConfig(), default_wt)
    inp = random_inputs(default_wt, 2, 2, PlannerConfig())
    for bad, msg in [(torch.ones(2, 4), "shape"), (torch.tensor([[1, 1, 1, 1, -0.1]] * 2), "social"),
                     (torch.tensor([[1, float("nan"), 1, 1, 1]] * 2), "heading"),
                     (torch.ones(3, 5), "shape")]:
        with pytest.raises(ValueError, match=msg):
            pl.plan(inp, bad)


# ---------------------------------------------------------------------- decisions


def test_output_shapes_and_consistency(default_wt):
    cfg = PlannerConfig()
    pl = SFWPlanner(cfg, default_wt)
    b = 16
    inp = random_inputs(default_wt, b, 4, cfg, seed=2)
    out = pl.plan(inp, random_weights(b), trajectories=True)
    assert out.cmd.shape == (b, 2) and out.costs.shape == (b, 5) and out.total.shape == (b, 44)
    assert out.valid.shape == (b, 44) and out.terms.shape == (b, 44, 5) and out.chosen.shape == (b,)
    assert out.trajectories.shape == (b, 44, 10, 2)
    assert torch.isinf(out.total[~out.valid]).all() and torch.isfinite(out.total[out.valid]).all()
    grid = out.source == GRID
    rows = grid.nonzero().squeeze(-1)
    assert torch.equal(out.cmd[grid], pl.candidates[out.chosen[grid]])
    assert torch.equal(out.costs[grid], out.terms[rows, out.chosen[grid]])
    assert (out.total[rows, out.chosen[grid]] <= out.total[grid].amin(-1) + cfg.tie_eps).all()
    assert (out.chosen[~grid] == -1).all()
    # trajectories start one step from the current pose and the first step of a straight candidate is straight
    step0 = out.trajectories[:, :, 0] - inp.pose[:, None, :2]
    assert (torch.linalg.vector_norm(step0, dim=-1) <= cfg.v_max * pl.dt + 1e-5).all()


def test_ties_prefer_higher_speed_then_lower_turn(room):
    """With every weight 0 all valid candidates tie: full speed straight ahead wins."""
    wt = build_world_tensors(room, "cpu")
    pl = SFWPlanner(PlannerConfig(), wt)
    out = pl.plan(_input((3.0, 3.0, 0.0)), torch.zeros(1, 5))
    assert out.cmd[0].tolist() == pytest.approx([0.6, 0.0])
    # heading cost only, waypoint to the left: a left turn, and the sharper one wins only on cost
    out = pl.plan(_input((3.0, 3.0, 0.0), waypoint=(3.0, 5.0)), torch.tensor([[0.0, 1.0, 0.0, 0.0, 0.0]]))
    assert out.cmd[0, 1] > 0


def test_goal_rules(room):
    wt = build_world_tensors(room, "cpu")
    cfg = PlannerConfig()
    pl = SFWPlanner(cfg, wt)
    w = pl.default_weights(1)
    out = pl.plan(_input((5.0, 3.0, 0.0), goal=(5.1, 3.0), waypoint=(5.1, 3.0)), w)
    assert out.source.item() == AT_GOAL and out.cmd.tolist() == [[0.0, 0.0]]
    # 1 m from the goal, waypoint 45 degrees to the left: the approach trajectory of the reference
    target = (5.0 + 0.5**0.5, 3.0 + 0.5**0.5)
    inp = _input((5.0, 3.0, 0.0), goal=target, waypoint=target)
    out = pl.plan(inp, w)
    assert out.source.item() == APPROACH
    v = cfg.v_min + (cfg.v_max - cfg.v_min) * 1.0 / cfg.approach_distance
    wz = cfg.min_rot_vel + (cfg.w_max - cfg.min_rot_vel) * 0.25
    assert out.cmd[0].tolist() == pytest.approx([v, wz], abs=1e-5)


def test_all_rejected_stops(room):
    """Facing a wall 1 cm beyond the inscribed radius at full speed: every candidate hits it."""
    wt = build_world_tensors(room, "cpu")
    pl = SFWPlanner(PlannerConfig(), wt)
    out = pl.plan(_input((9.55, 3.0, 0.0), vel=(0.6, 0.0)), pl.default_weights(1))
    assert not out.valid.any() and out.source.item() == BLOCKED and out.cmd.tolist() == [[0.0, 0.0]]


def test_person_collision_uses_both_radii(room):
    """A person standing 2.2 m ahead: full speed straight covers 1.5 m in the 2.5 s horizon, which touches
    them only with both radii counted (2.2 - 0.4 - 0.35 = 1.45 m; the reference's robot radius alone
    would leave 1.8 m). Braking (v = 0 candidates: 1.03 m under the 0.15 m/s^2 limit) stays valid. With
    the social force off the predicted person does not step back from the robot, so it stays put."""
    wt = build_world_tensors(room, "cpu")
    pl = SFWPlanner(PlannerConfig(sfm_people_weight=0.0), wt)
    inp = _input((3.0, 3.0, 0.0), vel=(0.6, 0.0), people=[(5.2, 3.0, 0.0, 0.0)])
    out = pl.plan(inp, pl.default_weights(1))
    straight = (pl.candidates[:, 1] == 0) & (pl.candidates[:, 0] == 0.6)
    assert not out.valid[0, straight].any()
    assert out.valid[0, pl.candidates[:, 0] == 0].all()


def test_rows_are_independent(default_wt):
    """A row's decision does not depend on the other rows of the batch."""
    for pred in ("exact", "cheap"):
        cfg = PlannerConfig(prediction=pred, laser_stride=5)
        pl = SFWPlanner(cfg, default_wt)
        inp = random_inputs(default_wt, 6, 5, cfg, seed=4)
        w = random_weights(6, seed=5)
        full = pl.plan(inp, w)
        for i in range(6):
            one = pl.plan(inp.index(i), w[i:i + 1])
            assert torch.equal(one.cmd[0], full.cmd[i])
            assert torch.allclose(one.costs[0], full.costs[i], atol=1e-5)


def test_row_groups_sort_rows_by_people_then_laser_points(default_wt):
    """Below 2 x group_rows rows one group; above, B // group_rows groups of at least group_rows rows that
    hold every row once, in the order of (perceived people, laser points)."""
    cfg = PlannerConfig(group_rows=8)
    inp = random_inputs(default_wt, 37, 9, cfg, seed=41)
    assert [len(g) for g in SFWPlanner(cfg, default_wt).row_groups(inp.index(slice(0, 15)))] == [15]
    assert [len(g) for g in SFWPlanner(replace(cfg, group_rows=0), default_wt).row_groups(inp)] == [37]
    groups = SFWPlanner(cfg, default_wt).row_groups(inp)
    assert [len(g) for g in groups] == [10, 9, 9, 9]
    order = torch.cat(groups)
    assert torch.equal(order.sort().values, torch.arange(37))
    key = [(int(inp.people_mask[r].sum()), int(inp.laser_mask[r].sum())) for r in order]
    assert key == sorted(key) and len(set(key)) > 4


@pytest.mark.parametrize("prediction", ["exact", "cheap"])
def test_grouped_rows_give_the_ungrouped_decisions(default_wt, prediction):
    """Planning a batch in groups of similar rows changes nothing a caller sees: the same choices, costs,
    validity and trajectories, row for row, also when every row of some group has w_s = 0 (the social work
    is still computed for them, as the ungrouped batch does when any of its rows weighs it)."""
    cfg = PlannerConfig(prediction=prediction, laser_stride=10)
    inp = random_inputs(default_wt, 48, 8, cfg, seed=43, near_goal_fraction=0.3)
    w = random_weights(48, seed=44)
    w[inp.people_mask.sum(-1) <= 3, 4] = 0.0  # the groups of the fewest people weigh no social work
    grouped, whole = SFWPlanner(replace(cfg, group_rows=8), default_wt), SFWPlanner(cfg, default_wt)
    groups = grouped.row_groups(inp)
    assert len(groups) == 6 and (w[groups[0], 4] == 0).all() and len(whole.row_groups(inp)) == 1
    a, b = grouped.plan(inp, w, trajectories=True), whole.plan(inp, w, trajectories=True)
    assert torch.equal(a.chosen, b.chosen) and torch.equal(a.source, b.source) and torch.equal(a.valid, b.valid)
    assert torch.equal(a.cmd, b.cmd) and torch.equal(a.trajectories, b.trajectories)
    assert torch.allclose(a.terms, b.terms, rtol=1e-6, atol=1e-6) and torch.equal(a.total.isinf(), b.total.isinf())
    assert (a.terms[groups[0], :, 4] > 0).any()


def test_dwa_skip_equals_sfw_with_zero_social_weight(default_wt):
    """DWA (w_s = 0 on every row) skips the social work; its choices equal the SFW planner's with w_s = 0
    computed with the social work present (forced by one extra row with w_s > 0)."""
    cfg = PlannerConfig(laser_stride=5)
    pl = SFWPlanner(cfg, default_wt)
    b = 24
    inp = random_inputs(default_wt, b + 1, 6, cfg, seed=8)
    w = random_weights(b + 1, seed=9)
    w[:b, 4] = 0.0
    with_social = pl.plan(inp, w)  # row b has w_s > 0, so C_s is computed for everyone
    dwa = pl.plan(inp.index(slice(0, b)), w[:b])
    assert torch.equal(dwa.cmd, with_social.cmd[:b]) and torch.equal(dwa.chosen, with_social.chosen[:b])
    assert (dwa.costs[:, 4] == 0).all() and (with_social.costs[:b, 4] > 0).any()


@pytest.mark.parametrize("costmap", ["static", "laser"])
def test_float32_agrees_with_float64(costmap):
    """Same choices and costs in float32 and float64. With the laser costmap a scan point on a cell
    boundary can round into the neighbouring cell, so there only most choices must agree."""
    wt32 = build_world_tensors(load_world("default"), "cpu")
    wt64 = build_world_tensors(load_world("default"), "cpu", dtype=torch.float64)
    cfg = PlannerConfig(laser_stride=10, costmap=costmap)
    inp = random_inputs(wt64, 64, 5, cfg, seed=12, dtype=torch.float64)
    w = random_weights(64, seed=13, dtype=torch.float64)
    o32 = SFWPlanner(cfg, wt32).plan(inp, w)
    o64 = SFWPlanner(replace(cfg, dtype="float64"), wt64).plan(inp, w)
    same = o32.chosen == o64.chosen
    if costmap == "static":
        assert same.float().mean() >= 0.95
        assert torch.allclose(o32.costs[same].double(), o64.costs[same], atol=1e-3)
    else:
        assert same.float().mean() >= 0.9
        other = [0, 1, 2, 4]
        assert (o32.costs[same][:, other].double() - o64.costs[same][:, other]).abs().median() < 1e-4


def test_cheap_prediction_mostly_agrees_with_exact(default_wt):
    """Cheap (shared) people prediction picks the exact prediction's candidate on most random states."""
    cfg = PlannerConfig(laser_stride=10)
    inp = random_inputs(default_wt, 100, 6, cfg, seed=21, min_people=1, near_goal_fraction=0.0)
    w = random_weights(100, seed=22)
    exact = SFWPlanner(cfg, default_wt).plan(inp, w)
    cheap = SFWPlanner(replace(cfg, prediction="cheap"), default_wt).plan(inp, w)
    assert (exact.chosen == cheap.chosen).float().mean() >= 0.8


@pytest.mark.integration
@pytest.mark.parametrize("prediction", ["exact", "cheap"])
def test_compiled_planner_matches_eager(default_wt, prediction):
    """``compile: true`` runs the same arithmetic as eager mode: same decisions and (to float32 rounding)
    the same cost terms, for a batch, for one row (planned twice inside) and with nobody perceived
    (people and laser slots padded to two) -- one compiled graph for all of them."""
    cfg = PlannerConfig(prediction=prediction)
    eager, compiled = SFWPlanner(cfg, default_wt), SFWPlanner(replace(cfg, compile=True), default_wt)
    cases = [(random_inputs(default_wt, 24, 6, cfg, seed=31, near_goal_fraction=0.3), random_weights(24, seed=32)),
             (random_inputs(default_wt, 1, 3, cfg, seed=33, min_people=3), random_weights(1, seed=34)),
             (random_inputs(default_wt, 3, 0, cfg, seed=35), random_weights(3, seed=36))]
    grouped = SFWPlanner(replace(cfg, compile=True, group_rows=2), default_wt)  # groups of 2-3 rows, one graph
    for inp, w in cases:
        a, b = eager.plan(inp, w), compiled.plan(inp, w)
        if inp.batch_size >= 4:
            assert torch.equal(grouped.plan(inp, w).chosen, a.chosen)
        assert torch.equal(a.chosen, b.chosen) and torch.equal(a.source, b.source)
        assert torch.allclose(a.cmd, b.cmd, atol=1e-6)
        assert torch.allclose(a.terms, b.terms, rtol=1e-4, atol=1e-4)
        assert torch.equal(a.valid, b.valid)


@pytest.mark.integration
def test_compiled_exact_rollout_is_one_graph(default_wt):
    """Every step of the compiled exact rollout sees its inputs in the same layout, so one graph serves all
    ten steps and other batch sizes and people counts (a permuted operand once lent its strides to the first
    step's outputs, and the second step compiled a graph of its own: ~40 s more start-up per process), one
    row included (planned twice; as an expanded view its zero strides once compiled another graph)."""
    from torch._dynamo.utils import counters

    # the static costmap (no laser costmap graph) and constants no other test compiles: only the step's graphs
    cfg = PlannerConfig(compile=True, costmap="static", people_velocity=0.55)
    planner = SFWPlanner(cfg, default_wt)
    before = counters["stats"]["unique_graphs"]
    planner.plan(random_inputs(default_wt, 16, 4, cfg, seed=51, min_people=4, near_goal_fraction=0.0),
                 random_weights(16, seed=52))
    assert counters["stats"]["unique_graphs"] - before == 1
    planner.plan(random_inputs(default_wt, 40, 7, cfg, seed=53, min_people=2, near_goal_fraction=0.0),
                 random_weights(40, seed=54))
    assert counters["stats"]["unique_graphs"] - before == 1
    one = random_inputs(default_wt, 1, 3, cfg, seed=55, min_people=3, near_goal_fraction=0.0)
    w = random_weights(1, seed=56)
    out = planner.plan(one, w)
    assert counters["stats"]["unique_graphs"] - before == 1
    eager = SFWPlanner(replace(cfg, compile=False), default_wt).plan(one, w)
    assert torch.equal(out.chosen, eager.chosen) and torch.equal(out.valid, eager.valid)


@pytest.mark.integration
def test_compiled_planner_compiles_per_config_not_per_world(default_wt):
    """The compiled step bakes the planner config's floats in (``sfw_rl.compiling``) but takes the map's
    placement as tensors: a second world reuses the graph, while a config with other constants gets a graph
    of its own -- never the first one's constants (each compiled result matches its own eager planner)."""
    from torch._dynamo.utils import counters

    def check(cfg: PlannerConfig, wt, seed: int):
        inp = random_inputs(wt, 16, 6, cfg, seed=seed, min_people=2, near_goal_fraction=0.0)
        w = random_weights(16, seed=seed + 1)
        a = SFWPlanner(cfg, wt).plan(inp, w)
        b = SFWPlanner(replace(cfg, compile=True), wt).plan(inp, w)
        assert torch.equal(a.chosen, b.chosen) and torch.equal(a.valid, b.valid)
        assert torch.allclose(a.terms, b.terms, rtol=1e-4, atol=1e-4)
        return inp, w, a

    cfg = PlannerConfig()
    check(cfg, default_wt, 41)
    graphs = counters["stats"]["unique_graphs"]
    check(cfg, build_world_tensors(load_world("paper_train")), 43)
    assert counters["stats"]["unique_graphs"] == graphs  # the same graph in another world
    slower = replace(cfg, max_trans_acc=0.3, people_velocity=0.6, robot_radius=0.35)
    inp, w, a = check(slower, default_wt, 41)
    assert counters["stats"]["unique_graphs"] > graphs  # other constants: a graph of their own
    assert not torch.allclose(a.terms, SFWPlanner(cfg, default_wt).plan(inp, w).terms)


# ---------------------------------------------------------------------- perception


def test_perceive_from_simulator():
    world = load_world("default")
    sim = Simulator(world, SimConfig(), batch_size=3, scenarios=["passing"])
    sim.reset()
    cfg = PlannerConfig(perception_range=5.0, laser_stride=1)
    inp = perceive(sim, sim.scan(), cfg)
    st = sim.state
    dist = torch.linalg.vector_norm(st.ped_pos - st.pose[:, None, :2], dim=-1)
    assert torch.equal(inp.people_mask, st.ped_mask & (dist <= 5.0))
    assert inp.laser_points.shape == (3, 360, 2) and inp.laser_mask.shape == (3, 360)
    ranges = sim.scan()
    assert not (inp.laser_mask & (ranges >= 3.0)).any()
    # no kept hit lies on a perceived person
    d = torch.linalg.vector_norm(inp.laser_points.unsqueeze(2) - st.ped_pos.unsqueeze(1), dim=-1)
    on_person = ((d < 0.36) & inp.people_mask.unsqueeze(1)).any(-1)
    assert not (on_person & inp.laser_mask).any()
    assert torch.equal(inp.waypoint, sim.waypoint(cfg.wp_tolerance))
    strided = perceive(sim, ranges, replace(cfg, laser_stride=5))
    assert strided.laser_points.shape == (3, 72, 2)


# ---------------------------------------------------------------------- closed loop


def test_rate_must_divide():
    assert control_hold(10.0, 0.1) == 1 and control_hold(5.0, 0.1) == 2
    with pytest.raises(ValueError, match="rate_hz"):
        control_hold(3.0, 0.1)


def test_closed_loop_sfw_and_dwa(room):
    """Open room, rows: SFW / DWA alone, SFW / DWA with a person walking head-on along the robot's line.
    All reach the goal; SFW keeps a larger minimum distance to the person than DWA."""
    sim = Simulator(room, SimConfig(), batch_size=4, scenarios=["empty", "headon"])
    sim.reset(scenario=torch.tensor([0, 0, 1, 1]))
    cfg = PlannerConfig(laser_stride=5)
    pl = SFWPlanner(cfg, sim.wt)
    w = pl.default_weights(4)
    w[1, 4] = w[3, 4] = 0.0  # DWA rows
    res = drive(sim, pl, w, record=True)
    assert res.success.all(), res
    assert not (res.collided_person | res.collided_wall).any()
    assert math.isinf(res.min_person_gap[0]) and math.isinf(res.min_person_gap[1])
    assert res.min_person_gap[2] > res.min_person_gap[3] > 0
    assert (res.path_length > 7.5).all() and (res.mean_speed > 0.2).all()
    n = res.record["pose"].shape[0]
    assert res.record["cmd"].shape == (n, 4, 2) and res.record["weights"].shape == (n, 4, 5)
    assert res.record["costs"].shape == (n, 4, 5) and res.record["people_pos"].shape == (n, 4, 1, 2)
    assert res.time.max() == pytest.approx(n * sim.cfg.dt, abs=1e-4)


def test_drive_max_time_and_callable_weights(room):
    sim = Simulator(room, SimConfig(), batch_size=2, scenarios=["empty"])
    sim.reset()
    pl = SFWPlanner(PlannerConfig(laser_stride=10, prediction="cheap"), sim.wt)
    calls = []

    def weights(state):
        calls.append(state.t.clone())
        return pl.default_weights(2)

    res = drive(sim, pl, weights, max_time=1.0)
    assert len(calls) == 10
    assert res.timed_out.all() and not res.success.any()
    assert res.time.tolist() == pytest.approx([1.0, 1.0], abs=1e-5)
