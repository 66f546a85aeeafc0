"""SFW planner behaviour the other fast tests leave open (mutants of sfw.py that survived `make mutation`):
the static lookup on a world with a non-zero origin, compaction and padding, dtypes, the costmap modes,
the collision reach, standing people through ``plan()``, weight errors, the SFM the planner applies, the
velocity ramp, the approach turn, the people prediction and the decision rules of a mixed batch. Every
test is fast (no compile, no closed loop) and its expected values are worked out by hand."""

from __future__ import annotations

import math
from dataclasses import fields, replace

import pytest
import torch

from sfw_rl.planner import AT_GOAL, BLOCKED, GRID, PlannerConfig, PlannerInput, SFWPlanner
from sfw_rl.planner.sfw import APPROACH, candidate_grid, compact, costmap_from_distance, planner_sfm
from sfw_rl.sim.maps import build_world_tensors
from sfw_rl.sim.world import parse_world
from sfw_rl.testing.planner_inputs import random_inputs
from tests.conftest import room_world

F32, F64 = torch.float32, torch.float64


@pytest.fixture(scope="module")
def room_wt():
    """The 10 x 10 closed room of conftest.room_world, origin (0, 0)."""
    return build_world_tensors(parse_world(room_world()), "cpu")


def _row(pose, vel=(0.0, 0.0), waypoint=None, goal=None, people=(), standing=None, scan=None,
         dtype=F32) -> PlannerInput:
    """One input row; people as (x, y, vx, vy), radius 0.35; ``scan``: points marking the laser costmap
    (None: one masked dummy point, so the laser costmap is empty). No SFM obstacle points."""
    x, y, th = pose
    wp = waypoint or (x + 2 * math.cos(th), y + 2 * math.sin(th))
    gl = goal or (x + 8 * math.cos(th), y + 8 * math.sin(th))
    ppl = list(people) or [(0.0, 0.0, 0.0, 0.0)]
    seen = [bool(people)] * len(ppl)
    stand = [False] * len(ppl) if standing is None else list(standing)
    pts = list(scan) if scan else [(0.0, 0.0)]
    t = lambda v: torch.tensor([v], dtype=dtype)  # noqa: E731
    return PlannerInput(pose=t(list(pose)), vel=t(list(vel)), waypoint=t(list(wp)), goal=t(list(gl)),
                        people_pos=t([p[:2] for p in ppl]), people_vel=t([p[2:] for p in ppl]),
                        people_mask=torch.tensor([seen]), people_radius=torch.full((1, len(ppl)), 0.35, dtype=dtype),
                        laser_points=torch.zeros(1, 0, 2, dtype=dtype), laser_mask=torch.zeros(1, 0, dtype=torch.bool),
                        people_standing=torch.tensor([stand]), scan_points=t(pts),
                        scan_mask=torch.tensor([[bool(scan)] * len(pts)]))


def _cat(rows: list[PlannerInput]) -> PlannerInput:
    """Rows of equal widths as one batch."""
    return PlannerInput(**{f.name: torch.cat([getattr(r, f.name) for r in rows]) for f in fields(PlannerInput)})


def _rotations(pl: SFWPlanner) -> torch.Tensor:
    """[C] bool: the candidates that turn in place (v = 0)."""
    return pl.candidates[:, 0] == 0


# ---------------------------------------------------------------------- static costmap lookup (T1)


def test_static_lookup_matches_the_distance_field_with_a_non_zero_origin():
    """On an open world whose origin is (-1, -3) (x != y, both non-zero) the planner's static lookup reads
    the same cell as WorldTensors.distance_at at the first and last grid row and column, on the bounds and
    off the map (0.1 m and 100 m beyond every side and corner): the clearance equals the distance field
    there (0 off the map) and the cost is nav2's inflation of it (inf off the map), without raising."""
    world = parse_world(room_world(bounds=[-1.0, -3.0, 5.0, 4.0], walls=[{"points": [[1, 0], [3, 0]]}],
                                   scenarios={"s": {"robot": {"start": [-0.5, -2.5, 0.0], "goal": [4.5, 3.5]}}}))
    wt = build_world_tensors(world, "cpu")
    pl = SFWPlanner(PlannerConfig(costmap="static"), wt)
    h, w = wt.shape
    assert (h, w) == (140, 120) and wt.origin == (-1.0, -3.0)
    c = wt.cell_centres()
    edges = torch.cat((c[0], c[h - 1], c[:, 0], c[:, w - 1]))
    x0, y0, x1, y1 = -1.0, -3.0, 5.0, 4.0
    xm, ym = 2.0, 0.5
    on_bounds = torch.tensor([[x0, ym], [x1, ym], [xm, y0], [xm, y1], [x0, y0], [x1, y0], [x0, y1], [x1, y1]])
    off = []
    for d in (0.1, 100.0):
        off += [[x0 - d, ym], [x1 + d, ym], [xm, y0 - d], [xm, y1 + d],
                [x0 - d, y0 - d], [x1 + d, y0 - d], [x0 - d, y1 + d], [x1 + d, y1 + d]]
    off = torch.tensor(off)
    xy = torch.cat((edges, on_bounds, off))
    cost, clr = pl._static_xy(xy[:, 0], xy[:, 1])
    want = wt.distance_at(xy)
    assert torch.equal(clr, want)
    assert torch.equal(torch.isinf(cost), torch.isinf(costmap_from_distance(want, 0.4, 0.55, 3.0)))
    fin = torch.isfinite(cost)
    assert torch.allclose(cost[fin], costmap_from_distance(want, 0.4, 0.55, 3.0)[fin], rtol=1e-6, atol=0)
    # off the map: no clearance, lethal
    n_off = off.shape[0]
    assert (clr[-n_off:] == 0).all() and torch.isinf(cost[-n_off:]).all()
    # the edges are free space (the only wall is inside), so they are a real test of the indexing
    assert (clr[:edges.shape[0]] > 0.5).all()
    # cell (0, 0) is the lower-left corner at the origin, 1 m left of and 3 m below the wall's end (1, 0)
    assert float(clr[0]) == pytest.approx(math.hypot(2.0 - 0.025, 3.0 - 0.025), abs=1e-5)
    assert torch.equal(pl.cell_cost(xy), cost)


# ---------------------------------------------------------------------- compaction (T-pad)


def test_compact_moves_valid_slots_first_and_pads_to_the_minimum():
    """compact keeps the valid slots of each row first and in order, cuts the width to the largest valid
    count, leaves an input already at that width unchanged, and pads with invalid zero slots (every
    tensor, whatever its trailing dims) up to ``minimum``."""
    pos = torch.arange(12.0).reshape(2, 3, 2) + 1  # [B,N,2], no zeros
    rad = torch.tensor([[0.25, 0.5, 0.75], [1.25, 1.5, 1.75]])  # [B,N]
    m, p, r = compact(torch.tensor([[True, False, True], [False, False, True]]), pos, rad)
    assert m.tolist() == [[True, True], [True, False]]
    assert p.tolist() == [[[1, 2], [5, 6]], [[11, 12], [7, 8]]]  # row 1: slot 2, then the first invalid one
    assert r.tolist() == [[0.25, 0.75], [1.75, 1.25]]
    # already as narrow as the largest valid count: unchanged, even with an invalid slot in front
    full = torch.tensor([[True, True], [False, True]])
    m, p = compact(full, pos[:, :2])
    assert torch.equal(m, full) and torch.equal(p, pos[:, :2])
    # padding: one slot, minimum 2
    m, p, r = compact(torch.tensor([[True], [False]]), pos[:, :1], rad[:, :1], minimum=2)
    assert m.shape == (2, 2) and p.shape == (2, 2, 2) and r.shape == (2, 2)
    assert m.tolist() == [[True, False], [False, False]]
    assert p.tolist() == [[[1, 2], [0, 0]], [[7, 8], [0, 0]]] and r.tolist() == [[0.25, 0.0], [1.25, 0.0]]
    # no slots at all (nobody perceived): two invalid zero slots
    m, p = compact(torch.zeros(2, 0, dtype=torch.bool), torch.zeros(2, 0, 2), minimum=2)
    assert m.tolist() == [[False, False]] * 2 and p.shape == (2, 2, 2) and not p.any()
    # compaction then padding: 3 slots, 1 valid at most, minimum 2
    m, p = compact(torch.tensor([[False, False, True], [False, False, False]]), pos, minimum=2)
    assert m.tolist() == [[True, False], [False, False]] and p[0, 0].tolist() == [5, 6]


# ---------------------------------------------------------------------- dtypes (T3)


def test_outputs_follow_the_configured_dtype():
    """Everything the planner returns has the config's dtype, whatever the world's: a float32 planner on a
    float64 world (both costmaps) returns float32 terms, costs and totals; a float64 planner has float64
    candidates and default weights holding the config's values exactly (not float32 roundings)."""
    world = parse_world(room_world())
    wt64 = build_world_tensors(world, "cpu", dtype=F64)
    cfg = PlannerConfig(costmap="both")
    pl = SFWPlanner(cfg, wt64)
    assert pl.cost_grid.dtype == F32 and pl.distance_grid.dtype == F32 and pl.local_costmap.table.dtype == F32
    out = pl.plan(random_inputs(wt64, 2, 2, cfg, seed=3, dtype=F64), pl.default_weights(2))
    assert (out.terms.dtype, out.costs.dtype, out.total.dtype, out.cmd.dtype) == (F32,) * 4
    for mode in ("laser", "static"):  # each costmap alone as well
        one = SFWPlanner(replace(cfg, costmap=mode), wt64)
        assert one.plan(random_inputs(wt64, 2, 2, cfg, seed=3), one.default_weights(2)).terms.dtype == F32

    cfg64 = PlannerConfig(dtype="float64")
    pl = SFWPlanner(cfg64, build_world_tensors(world, "cpu"))
    assert pl.candidates.dtype == F64 and pl.cost_grid.dtype == F64
    assert pl.candidates[:, 0].unique().tolist() == [0.6 * i / 4 for i in range(5)]  # 0.15 exactly, not 0.15000000596
    assert pl.candidates[:, 1].unique().tolist() == [1.5 * k / 4 for k in range(-4, 5)]
    assert candidate_grid(cfg64, dtype=F64)[0].tolist() == [0.0, 0.375] and candidate_grid(cfg64).dtype == F32
    wd = pl.default_weights(2)
    assert wd.dtype == F64 and wd.tolist() == [[1.0, 0.6, 0.8, 2.0, 2.0]] * 2
    out = pl.plan(_row((3.0, 5.0, 0.0)), pl.default_weights(1))
    assert out.terms.dtype == F64 and out.cmd.dtype == F64


# ---------------------------------------------------------------------- costmap modes (T4)


def test_costmap_modes_laser_static_both(room_wt):
    """C_o comes from the laser costmap only (``laser``), the static map only (``static``) or the larger of
    both per step (``both``). Row 0: 0.47 m from a wall with an empty scan (static cost > 0, laser 0).
    Row 1: mid-room with a scanned obstacle point 1 m ahead (laser cost > 0, static 0)."""
    rows = _cat([_row((5.0, 0.47, 0.0)), _row((5.0, 5.0, 0.0), scan=[(6.0, 5.0)])])
    c_o, valid = {}, {}
    for mode in ("laser", "static", "both"):
        pl = SFWPlanner(PlannerConfig(costmap=mode), room_wt)
        out = pl.plan(rows, pl.default_weights(2))
        c_o[mode], valid[mode] = out.terms[..., 3], out.valid
    assert (c_o["laser"][0] == 0).all() and (c_o["laser"][1][valid["laser"][1]] > 0).any()
    assert (c_o["static"][1] == 0).all() and (c_o["static"][0][valid["static"][0]] > 0).any()
    # one of the two is 0 at every step of every rollout here, so the per-step maximum sums to their sum
    assert torch.allclose(c_o["both"], c_o["laser"] + c_o["static"], rtol=1e-6, atol=0)
    assert torch.equal(valid["both"], valid["laser"] & valid["static"])
    # 0.475 m from the wall (cell centre), turning in place: C_o is the static cost of that cell
    pl = SFWPlanner(PlannerConfig(costmap="static"), room_wt)
    want = 252 * math.exp(-3 * (0.475 - 0.4)) / 255
    assert c_o["static"][0, _rotations(pl)].tolist() == pytest.approx([want] * 8, rel=1e-5)


# ---------------------------------------------------------------------- collision reach (T5)


@pytest.mark.parametrize(("wall_margin", "safety_margin", "ok"),
                         [(0.03, 0.05, False), (0.0, 0.05, True), (0.03, 0.0, True), (0.0, 0.08, False),
                          (0.07, 0.0, True), (0.08, 0.0, False)])
def test_wall_reach_adds_every_margin(room_wt, wall_margin, safety_margin, ok):
    """A state is rejected when the map clearance is below robot_radius + wall_margin + safety_margin:
    turning in place 0.475 m (cell centre) from a wall is valid up to a reach of 0.475."""
    cfg = PlannerConfig(costmap="static", wall_margin=wall_margin, safety_margin=safety_margin)
    pl = SFWPlanner(cfg, room_wt)
    assert pl.wall_reach == pytest.approx(0.4 + wall_margin + safety_margin)
    out = pl.plan(_row((5.0, 0.47, 0.0)), pl.default_weights(1))
    assert out.valid[0, _rotations(pl)].tolist() == [ok] * 8


@pytest.mark.parametrize(("person_margin", "safety_margin", "ok"),
                         [(0.02, 0.05, False), (0.02, 0.0, True), (0.0, 0.06, False), (0.04, 0.0, True)])
def test_person_reach_adds_both_margins(room_wt, person_margin, safety_margin, ok):
    """A standing person whose gap to the robot is 0.05 m (centres 0.8 m apart, radii 0.4 + 0.35) rejects
    turning in place once person_margin + safety_margin exceeds 0.05."""
    cfg = PlannerConfig(costmap="static", person_margin=person_margin, safety_margin=safety_margin,
                        sfm_people_weight=0.0)
    pl = SFWPlanner(cfg, room_wt)
    assert pl.person_reach == pytest.approx(person_margin + safety_margin)
    out = pl.plan(_row((5.0, 5.0, 0.0), people=[(5.8, 5.0, 0.0, 0.0)], standing=[True]), pl.default_weights(1))
    assert out.valid[0, _rotations(pl)].tolist() == [ok] * 8


# ---------------------------------------------------------------------- standing people through plan() (T6)


@pytest.mark.parametrize("prediction", ["exact", "cheap"])
def test_plan_keeps_standing_people_after_compaction(room_wt, prediction):
    """A standing person in slot 1 behind an unperceived slot 0 is still standing after plan() compacts the
    people: the terms equal a rollout of that person alone in slot 0, standing, and differ from the same
    person walking (the robot's force would push a walker)."""
    pl = SFWPlanner(PlannerConfig(costmap="static", prediction=prediction), room_wt)
    pose, vel = (2.0, 5.0, 0.0), (0.5, 0.0)
    person = (3.6, 5.1, 0.0, 0.0)
    two = _row(pose, vel, people=[(6.0, 3.0, 0.0, 0.0), person], standing=[False, True])
    two.people_mask[0, 0] = False
    w = pl.default_weights(1)
    got = pl.plan(two, w).terms
    cands = pl.candidates.unsqueeze(0)
    alone = pl.rollout(_row(pose, vel, people=[person], standing=[True]), cands)["terms"]
    walking = pl.rollout(_row(pose, vel, people=[person], standing=[False]), cands)["terms"]
    assert torch.allclose(got, alone, rtol=1e-5, atol=1e-6)
    assert (got - walking).abs().amax() > 1e-3


# ---------------------------------------------------------------------- weights, SFM (T7, T2)


def test_weight_error_names_the_first_bad_entry(room_wt):
    """A single bad weight is named by its row and name; with several, the first in row-major order."""
    pl = SFWPlanner(PlannerConfig(), room_wt)
    inp = _cat([_row((3.0, 5.0, 0.0)), _row((3.0, 4.0, 0.0))])
    w = torch.ones(2, 5)
    w[1, 2] = -1.0
    with pytest.raises(ValueError, match=r"row 1 velocity must be finite and >= 0, got -1.0"):
        pl.plan(inp, w)
    w[0, 3] = float("inf")
    with pytest.raises(ValueError, match=r"row 0 costmap .* got inf"):
        pl.plan(inp, w)


def test_planner_sfm_applies_the_config():
    """The planner's SFM takes the config's goal, obstacle and people weights and obstacle mode (not the
    lightsfm defaults); the default config's obstacle mode is "mean" while SFMParams' is "sum"."""
    cfg = replace(PlannerConfig(), sfm_goal_weight=1.5, sfm_obstacle_weight=7.0, sfm_people_weight=1.0,
                  obstacle_mode="nearest")
    p = planner_sfm(cfg)
    assert (p.goal_weight, p.obstacle_weight, p.social_weight, p.obstacle_mode) == (1.5, 7.0, 1.0, "nearest")
    assert planner_sfm(PlannerConfig()).obstacle_mode == "mean"
    wt = build_world_tensors(parse_world(room_world()), "cpu")
    sfm = SFWPlanner(cfg, wt).sfm
    assert (sfm.goal_weight, sfm.obstacle_weight, sfm.obstacle_mode) == (1.5, 7.0, "nearest")


# ---------------------------------------------------------------------- rollout default, ties (T8, T9)


def test_rollout_scores_the_social_work_by_default(room_wt):
    """rollout() without ``social`` computes C_s, and agrees with plan()'s terms (person 1.2 m ahead)."""
    pl = SFWPlanner(PlannerConfig(costmap="static"), room_wt)
    inp = _row((3.0, 5.0, 0.0), vel=(0.3, 0.0), people=[(4.2, 5.0, 0.0, 0.0)])
    terms = pl.rollout(inp, pl.candidates.unsqueeze(0))["terms"]
    assert (terms[0, :, 4] > 0).all()
    assert torch.allclose(terms, pl.plan(inp, pl.default_weights(1)).terms, rtol=1e-6, atol=0)


def test_exact_ties_with_tie_eps_zero(room_wt):
    """With ``tie_eps = 0`` the pick is the lowest total, and exact ties still go to the highest speed:
    heading cost only, waypoint straight ahead, every straight candidate scores 0 and full speed wins."""
    pl = SFWPlanner(PlannerConfig(tie_eps=0.0), room_wt)
    out = pl.plan(_row((3.0, 5.0, 0.0), waypoint=(6.0, 5.0)), torch.tensor([[0.0, 1.0, 0.0, 0.0, 0.0]]))
    assert out.source.item() == GRID and out.cmd[0].tolist() == [pytest.approx(0.6), 0.0]
    assert float(out.total[0, out.chosen[0]]) == float(out.total[0].amin()) == 0.0
    assert int((out.total[0] == 0).sum()) == 4  # the four straight speeds tie


# ---------------------------------------------------------------------- robot and people motion


def _unicycle(x, y, th, v, w, vc, wc, steps=10, dt=0.25, av=0.15 * 0.25, aw=0.52 * 0.25):
    """The rollout's robot by hand: (v, w) step toward (vc, wc) by at most max_trans_acc dt, max_rot_acc dt,
    then a midpoint unicycle step. Returns the positions, the final heading and the final speed."""
    xy = []
    for _ in range(steps):
        v += max(-av, min(av, vc - v))
        w += max(-aw, min(aw, wc - w))
        mid = th + 0.5 * w * dt
        x, y, th = x + v * math.cos(mid) * dt, y + v * math.sin(mid) * dt, th + w * dt
        xy.append((x, y))
    return xy, th, v


def test_rollout_ramps_the_velocity_under_the_acceleration_limits(room_wt):
    """From (v, w) = (0.3, 0.5) the rollout's speed and turn rate move toward each candidate by at most
    0.15 * 0.25 m/s and 0.52 * 0.25 rad/s per 0.25 s step, speeding up, braking to a stop and holding: the
    positions, the final speed (C_v) and the final heading (C_h) match a hand-written midpoint unicycle."""
    pl = SFWPlanner(PlannerConfig(costmap="static"), room_wt)
    pose, vel, wp = (3.0, 5.0, 0.3), (0.3, 0.5), (6.0, 6.0)
    cands = [(0.6, -1.5), (0.0, 1.5), (0.3, 0.5)]
    roll = pl.rollout(_row(pose, vel, waypoint=wp), torch.tensor([cands]), trajectories=True)
    for k, (vc, wc) in enumerate(cands):
        xy, th, v = _unicycle(*pose, *vel, vc, wc)
        assert roll["xy"][0, k].tolist() == [pytest.approx(list(p), abs=2e-5) for p in xy], (vc, wc)
        c_h = abs(math.remainder(math.atan2(wp[1] - xy[-1][1], wp[0] - xy[-1][0]) - th, 2 * math.pi)) / math.pi
        assert roll["terms"][0, k, 1:3].tolist() == pytest.approx([c_h, abs(0.6 - v) / 0.6], abs=2e-5)
    assert _unicycle(*pose, *vel, 0.0, 1.5)[2] == 0.0  # the braking candidate does stop


def test_approach_command_turns_by_the_bearing_relative_to_the_heading(room_wt):
    """The approach turn rate follows the waypoint's bearing relative to the robot's heading (wrapped to
    [-pi, pi]): heading +y with the goal 60 degrees to the right turns right; heading 3.0 rad with the goal
    at -2.8 rad (relative -5.8, wrapped +0.483) turns left. Speed: v_min + (v_max - v_min) * 1.2 / 1.5."""
    cfg = PlannerConfig(costmap="static")
    pl = SFWPlanner(cfg, room_wt)
    rows, want = [], []
    for (x, y, yaw), angle in (((5.0, 3.0, math.pi / 2), math.pi / 6), ((5.0, 5.0, 3.0), -2.8)):
        target = (x + 1.2 * math.cos(angle), y + 1.2 * math.sin(angle))
        rows.append(_row((x, y, yaw), goal=target, waypoint=target))
        rel = math.remainder(angle - yaw, 2 * math.pi)
        want.append([0.08 + 0.52 * 1.2 / 1.5, math.copysign(0.52 + 0.98 * abs(rel) / math.pi, rel)])
    assert want[0][1] == pytest.approx(-(0.52 + 0.98 / 3)) and want[1][1] > 0.52
    out = pl.plan(_cat(rows), pl.default_weights(2))
    assert out.source.tolist() == [APPROACH, APPROACH]
    assert out.cmd.tolist() == [pytest.approx(w, abs=1e-5) for w in want]


def test_predicted_people_walk_to_their_naive_goal_and_brake_inside_its_radius(room_wt):
    """With no social forces (sfm_people_weight 0) a predicted person walks at people_velocity 0.5 straight
    at the naive goal p + 1 s * v (goal weight 2 / relaxation 0.5 s * 0.25 s = 1: the speed is reached in
    one step) and, within people_radius 0.35 of it, only brakes (speed halved every step, never sped up).
    Person A (0.45 m from its goal) walks one step then brakes; person B (0.32 m) brakes from the start."""
    for prediction in ("exact", "cheap"):
        pl = SFWPlanner(PlannerConfig(costmap="static", sfm_people_weight=0.0, prediction=prediction), room_wt)
        inp = _row((2.0, 5.0, 0.0), people=[(7.0, 5.0, 0.0, -0.45), (3.0, 8.0, 0.32, 0.0)])
        people = pl.rollout(inp, torch.tensor([[[0.3, 0.0]]]), trajectories=True)["people"][0, 0]  # [T,P,2]
        ya, vya = [4.875], -0.25  # A: one step at 0.5 m/s, then 0.325 m from its goal: braking
        xb, vxb = [], 0.32
        for _ in range(9):
            ya.append(ya[-1] + vya * 0.25)
            vya /= 2
        for _ in range(10):
            vxb /= 2
            xb.append((xb[-1] if xb else 3.0) + vxb * 0.25)
        assert people[:, 0, 1].tolist() == pytest.approx(ya, abs=1e-5), prediction
        assert people[:, 1, 0].tolist() == pytest.approx(xb, abs=1e-5), prediction
        assert (people[:, 0, 0] == 7.0).all() and (people[:, 1, 1] == 8.0).all()


# ---------------------------------------------------------------------- decision rules (T-rules)


def test_decision_rules_of_a_mixed_batch():
    """One batch of five rows, each decided on its own: blocked with the goal far (BLOCKED), blocked with
    the goal 1 m behind (the approach is rejected too: BLOCKED), approaching a goal 1 m away at 45 degrees
    (APPROACH, the reference's command), free with the goal far (GRID, not the approach) and at the goal
    (AT_GOAL). Stopped rows command (0, 0) with zero costs and chosen -1."""
    wt = build_world_tensors(parse_world(room_world(bounds=[0, 0, 10, 6], walls=[
        {"points": [[0, 0], [10, 0], [10, 6], [0, 6]], "closed": True}],
        scenarios={"s": {"robot": {"start": [1.0, 3.0, 0.0], "goal": [9.0, 3.0]}}})), "cpu")
    cfg = PlannerConfig()
    pl = SFWPlanner(cfg, wt)
    target = (5.0 + 0.5**0.5, 3.0 + 0.5**0.5)
    rows = [_row((9.55, 3.0, 0.0), vel=(0.6, 0.0)),
            _row((9.55, 3.0, 0.0), vel=(0.6, 0.0), goal=(8.55, 3.0), waypoint=(8.55, 3.0)),
            _row((5.0, 3.0, 0.0), goal=target, waypoint=target),
            _row((3.0, 3.0, 0.0)),
            _row((5.0, 3.0, 0.0), goal=(5.1, 3.0), waypoint=(5.1, 3.0))]
    out = pl.plan(_cat(rows), pl.default_weights(5))
    assert out.source.tolist() == [BLOCKED, BLOCKED, APPROACH, GRID, AT_GOAL]
    assert not out.valid[:2].any() and out.valid[3].any()
    for r in (0, 1, 4):
        assert out.cmd[r].tolist() == [0.0, 0.0] and out.costs[r].tolist() == [0.0] * 5
    assert out.chosen[[0, 1, 2, 4]].tolist() == [-1] * 4
    v = cfg.v_min + (cfg.v_max - cfg.v_min) * 1.0 / cfg.approach_distance
    wz = cfg.min_rot_vel + (cfg.w_max - cfg.min_rot_vel) * 0.25
    assert out.cmd[2].tolist() == pytest.approx([v, wz], abs=1e-5)
    assert out.cmd[3].tolist() == pytest.approx(pl.candidates[out.chosen[3]].tolist())
    # each row decides as it would alone
    for r, row in enumerate(rows):
        alone = pl.plan(row, pl.default_weights(1))
        assert alone.source.item() == out.source[r].item()
        assert torch.allclose(alone.cmd[0], out.cmd[r], atol=1e-6)
