"""The batched SFW planner against its scalar reference (loops, math module) on random states."""

from __future__ import annotations

import math

import pytest
import torch

from sfw_rl.planner import PlannerConfig, SFWPlanner
from sfw_rl.sim.maps import build_world_tensors
from sfw_rl.sim.sfm import SFMParams, robot_interaction
from sfw_rl.sim.world import load_world
from sfw_rl.testing.planner_inputs import random_inputs, random_weights
from sfw_rl.testing.reference_planner import ScalarPlanner, obstacle_force, scalar_states, social_force

F64 = torch.float64
# the scalar reference is the reference planner: the static costmap and the bare collision test (no margins)
REF = dict(costmap="static", safety_margin=0.0, person_margin=0.0)


@pytest.fixture(scope="module")
def world64():
    return build_world_tensors(load_world("default"), "cpu", dtype=F64)


def test_scalar_sfm_matches_reference_vectors():
    """The reference's own SFM formulas reproduce the test vectors of docs/model.md section 1."""
    p = SFMParams()
    fx, fy = social_force(2, 0.3, -1, 0, 0, 0, 0.5, 0, p, 0.0)  # on the pedestrian from the robot
    assert (fx, fy) == pytest.approx((0.37966, 0.46238), abs=1e-4)
    fx, fy = social_force(0, 0, 0.5, 0, 2, 0.3, -1, 0, p, 0.005)  # on the robot from the pedestrian
    assert (fx, fy) == pytest.approx((-0.36882, -0.45638), abs=1e-4)
    ox, oy = obstacle_force(0, 0, 0.35, [(0, 1), (1, 1)], p)
    assert (ox, oy) == pytest.approx((-0.03456, -0.42230), abs=1e-4)
    work = math.hypot(-0.36882, -0.45638) + math.hypot(ox, oy) + 0.59828
    assert work == pytest.approx(1.60877, abs=1e-4)


def test_scalar_social_work_equals_sim_sfm():
    """Scalar social work of one state equals sfm.robot_interaction's (mean obstacle mode)."""
    cfg = PlannerConfig(dtype="float64")
    wt = build_world_tensors(load_world("default"), "cpu", dtype=F64)
    ref = ScalarPlanner(cfg, wt)
    people = [[2.0, 0.3, -1.0, 0.0], [1.0, -1.5, 0.2, 0.4]]
    points = [(0.0, 1.0), (1.0, 1.0), (-0.5, -0.9)]
    w_ref = ref.social_work(0.0, 0.0, 0.5, 0.0, people, points)
    t = lambda x: torch.tensor(x, dtype=F64)  # noqa: E731
    _, _, _, w = robot_interaction(t([0.0, 0.0]), t([0.5, 0.0]), cfg.robot_radius, t([p[:2] for p in people]),
                                   t([p[2:] for p in people]), torch.ones(2, dtype=torch.bool), t(points),
                                   torch.ones(3, dtype=torch.bool), ref.sfm)
    assert float(w) == pytest.approx(w_ref, abs=1e-7)


def _compare(cfg: PlannerConfig, wt, n: int, seed: int) -> tuple[int, list[str]]:
    inp = random_inputs(wt, n, 8, cfg, seed=seed, dtype=F64)
    weights = random_weights(n, seed=seed + 1, dtype=F64)
    out = SFWPlanner(cfg, wt).plan(inp, weights)
    ref = ScalarPlanner(cfg, wt)
    problems = []
    for i, s in enumerate(scalar_states(inp)):
        r = ref.plan(s, weights[i].tolist())
        if (r["chosen"], r["source"]) != (int(out.chosen[i]), int(out.source[i])):
            problems.append(f"row {i}: reference chose {r['chosen']} ({r['source']}), batched "
                            f"{int(out.chosen[i])} ({int(out.source[i])})")
            continue
        if r["valid"] != out.valid[i].tolist():
            problems.append(f"row {i}: validity differs")
        if tuple(float(c) for c in out.cmd[i]) != pytest.approx(r["cmd"], abs=1e-9):
            problems.append(f"row {i}: cmd {out.cmd[i].tolist()} vs {r['cmd']}")
        err = max(abs(a - float(b)) for a, b in zip(r["costs"], out.costs[i], strict=True))
        if err > 1e-4:
            problems.append(f"row {i}: cost terms differ by {err:.2e}")
    return int(out.source.eq(0).sum()), problems


def test_batched_equals_reference_exact(world64):
    """200 random states (0-8 people, random weights in the paper's ranges): same command and source,
    same validity of every candidate, the chosen five costs within 1e-4."""
    cfg = PlannerConfig(dtype="float64", laser_stride=10, prediction="exact", **REF)
    grid_rows, problems = _compare(cfg, world64, 200, seed=11)
    assert not problems, "\n".join(problems[:10])
    assert grid_rows > 100  # most rows exercise the grid (the rest: approach, goal, blocked)


def test_batched_equals_reference_cheap(world64):
    cfg = PlannerConfig(dtype="float64", laser_stride=10, prediction="cheap", **REF)
    _, problems = _compare(cfg, world64, 60, seed=23)
    assert not problems, "\n".join(problems[:10])


def test_batched_equals_reference_sum_mode_all_beams(world64):
    """The other obstacle mode and the full 360-beam scan, on fewer states."""
    cfg = PlannerConfig(dtype="float64", laser_stride=1, obstacle_mode="sum", **REF)
    _, problems = _compare(cfg, world64, 20, seed=5)
    assert not problems, "\n".join(problems[:10])
