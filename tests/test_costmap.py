"""Laser-marked local costmap (sfw_rl.planner.costmap): nav2 obstacle + inflation layers, batched."""

from __future__ import annotations

import math

import pytest
import torch

from sfw_rl.planner import PlannerConfig, SFWPlanner
from sfw_rl.planner import costmap as costmap_module
from sfw_rl.planner.costmap import _NONE, LocalCostmap, _doubling_steps
from sfw_rl.planner.perception import PlannerInput
from sfw_rl.planner.sfw import costmap_from_distance
from sfw_rl.sim.maps import build_world_tensors
from sfw_rl.sim.world import load_world, parse_world
from sfw_rl.testing.planner_inputs import random_inputs, random_weights
from tests.conftest import room_world


def _brute_force(lc: LocalCostmap, pose: torch.Tensor, points: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """Cost of every query cell from the distance between cell centres and marked cells, by loops."""
    res, q = lc.res, lc.q
    side = lc.side
    out = torch.zeros(pose.shape[0], side * side, dtype=torch.float64)
    for b in range(pose.shape[0]):
        cx, cy = math.floor(pose[b, 0] / res), math.floor(pose[b, 1] / res)
        marks = set()
        for (x, y), m in zip(points[b].tolist(), mask[b].tolist(), strict=True):
            if m and math.hypot(x - pose[b, 0], y - pose[b, 1]) <= lc.obstacle_max_range:
                marks.add((math.floor(x / res), math.floor(y / res)))
        marks = torch.tensor(sorted(marks), dtype=torch.float64).reshape(-1, 2)
        cols = torch.arange(side, dtype=torch.float64) + cx - q
        rows = torch.arange(side, dtype=torch.float64) + cy - q
        gy, gx = torch.meshgrid(rows, cols, indexing="ij")
        if len(marks):
            d = torch.cdist(torch.stack((gx.reshape(-1), gy.reshape(-1)), -1), marks).amin(-1) * res
        else:
            d = torch.full((side * side,), math.inf, dtype=torch.float64)
        out[b] = costmap_from_distance(d, 0.4, 0.55, 3.0)
    return out


def test_inflation_matches_nav2_formula_on_random_scans():
    """Every query cell's cost equals nav2's inflation of its distance to the nearest marked cell
    (lethal within the inscribed radius, 252 exp(-3 (d - r)) / 255 out to 0.55 m, 0 beyond)."""
    wt = build_world_tensors(load_world("default"), "cpu")
    cfg = PlannerConfig()
    inp = random_inputs(wt, 4, 6, cfg, seed=5, min_people=3)
    lc = LocalCostmap(5.0, 0.05, 0.55, 0.4, 3.0, 2.5, 1.5, torch.device("cpu"), torch.float64)
    dist2, ox, oy = lc.build(inp.pose.double(), inp.scan_points.double(), inp.scan_mask)
    got = lc.table[dist2.long()]
    want = _brute_force(lc, inp.pose.double(), inp.scan_points.double(), inp.scan_mask)
    assert torch.equal(torch.isinf(got), torch.isinf(want))
    fin = torch.isfinite(want)
    assert torch.allclose(got[fin], want[fin], atol=1e-9)
    assert (want[fin] > 0).any() and torch.isinf(want).any()  # both bands occur
    # lookup at cell centres returns the same costs
    side = lc.side
    col = torch.arange(side, dtype=torch.float64).repeat(side)
    row = torch.arange(side, dtype=torch.float64).repeat_interleave(side)
    x = ox + (col + 0.5) * lc.res
    y = oy + (row + 0.5) * lc.res
    assert torch.equal(lc.lookup(dist2, ox, oy, x, y).isinf(), torch.isinf(want))


def _input(people, pose=(2.0, 5.0, 0.0), scan=True):
    """One row in an empty room: the robot, people standing, and a synthetic scan of their near sides."""
    pos = torch.tensor([[p for p in people]], dtype=torch.float32).reshape(1, -1, 2)
    n = pos.shape[1]
    ang = torch.linspace(0, 2 * math.pi, 73)[:-1]
    ring = pos[0, :, None, :] + 0.35 * torch.stack((torch.cos(ang), torch.sin(ang)), -1)  # [n,72,2]
    pts = ring.reshape(1, -1, 2)
    return PlannerInput(pose=torch.tensor([pose]), vel=torch.tensor([[0.3, 0.0]]),
                        waypoint=torch.tensor([[pose[0] + 2.0, pose[1]]]), goal=torch.tensor([[9.0, pose[1]]]),
                        people_pos=pos, people_vel=torch.zeros(1, n, 2), people_mask=torch.ones(1, n, dtype=torch.bool),
                        people_radius=torch.full((1, n), 0.35), laser_points=torch.zeros(1, 0, 2),
                        laser_mask=torch.zeros(1, 0, dtype=torch.bool),
                        people_standing=torch.ones(1, n, dtype=torch.bool),
                        scan_points=pts if scan else None,
                        scan_mask=torch.ones(1, pts.shape[1], dtype=torch.bool) if scan else None)


def test_people_are_inflated_obstacles_in_the_laser_costmap_only():
    """A person 1.3 m to the robot's front-left: the laser costmap charges candidates that pass close to
    them (C_o > 0), the static costmap of an empty room does not; 'both' takes the larger."""
    wt = build_world_tensors(parse_world(room_world()), "cpu")
    inp = _input([(3.0, 5.95)])
    costs = {}
    for mode in ("laser", "static", "both"):
        pl = SFWPlanner(PlannerConfig(costmap=mode, sfm_people_weight=0.0), wt)
        costs[mode] = pl.rollout(pl._compacted(inp), pl.candidates.unsqueeze(0))["terms"][0, :, 3]
    assert (costs["static"] == 0).all()
    assert (costs["laser"] > 0).any()
    assert torch.equal(costs["both"], torch.maximum(costs["laser"], costs["static"]))


def test_costmap_weight_matters_more_with_the_laser_costmap():
    """The issue measured that w_o barely mattered with the static costmap (people are not in it): on
    random states w_o = 0.5 vs 3.0 changes no choice there, and some with the laser costmap (the
    inflation band is only 0.55 - 0.4 = 0.15 m wide, so it stays a small share)."""
    wt = build_world_tensors(load_world("default"), "cpu")
    changed = {}
    for mode in ("static", "laser"):
        cfg = PlannerConfig(costmap=mode)
        inp = random_inputs(wt, 128, 6, cfg, seed=21, min_people=2, near_goal_fraction=0.0)
        pl = SFWPlanner(cfg, wt)
        w = random_weights(128, seed=22)
        lo, hi = w.clone(), w.clone()
        lo[:, 3], hi[:, 3] = 0.5, 3.0
        changed[mode] = float((pl.plan(inp, lo).chosen != pl.plan(inp, hi).chosen).float().mean())
    assert changed["laser"] > max(changed["static"], 0.02), changed


def test_rows_are_independent_and_batched():
    """A row's laser costmap does not depend on the other rows (one tensor program for all rows)."""
    wt = build_world_tensors(load_world("default"), "cpu")
    cfg = PlannerConfig()
    inp = random_inputs(wt, 6, 5, cfg, seed=8)
    lc = SFWPlanner(cfg, wt).local_costmap
    full = lc.build(inp.pose, inp.scan_points, inp.scan_mask)
    for i in range(6):
        one = lc.build(inp.pose[i:i + 1], inp.scan_points[i:i + 1], inp.scan_mask[i:i + 1])
        for a, b in zip(full, one, strict=True):
            assert torch.equal(a[i:i + 1], b)


@pytest.mark.parametrize("bytes_fast", [True, False])
def test_compiled_transform_gives_the_same_distances(bytes_fast, monkeypatch):
    """``compile: true`` builds the grid in uint8 where inductor vectorises bytes (AVX-512) and in float32
    elsewhere; both (forced here, whatever this CPU is) must give the eager uint8 transform's squared
    distances exactly, marks at the region's edge included, and the same costs."""
    monkeypatch.setattr(costmap_module, "compiled_bytes_are_fast", lambda device: bytes_fast)
    wt = build_world_tensors(load_world("default"), "cpu")
    inp = random_inputs(wt, 5, 4, PlannerConfig(), seed=12)
    args = (5.0, 0.05, 0.55, 0.4, 3.0, 2.5, 1.5, torch.device("cpu"), torch.float32)
    eager, compiled = LocalCostmap(*args), LocalCostmap(*args, compile=True)
    assert (eager.grid_dtype, compiled.grid_dtype) == (torch.uint8, torch.uint8 if bytes_fast else torch.float32)
    scan = (inp.pose, inp.scan_points, inp.scan_mask)
    a, b = eager.build(*scan), compiled.build(*scan)
    assert b[0].dtype == compiled.grid_dtype
    assert torch.equal(a[0].long(), b[0].long()) and torch.equal(a[1], b[1]) and torch.equal(a[2], b[2])
    assert (a[0] == 0).any() and (a[0] > eager.k ** 2).any()  # marked cells and cells with none in reach
    assert torch.equal(eager.lookup(*a, inp.pose[:, :1], inp.pose[:, 1:2]),
                       compiled.lookup(*b, inp.pose[:, :1], inp.pose[:, 1:2]))


def test_compiled_grid_dtype_follows_the_vector_width():
    """Bytes only where inductor's CPU kernels are 512 bits wide (the capability ``ATEN_CPU_CAPABILITY``
    also steers); other devices keep float32."""
    wide = torch.backends.cpu.get_cpu_capability() == "AVX512"
    assert costmap_module.compiled_bytes_are_fast("cpu") is wide
    assert costmap_module.compiled_bytes_are_fast(torch.device("cuda")) is False


def test_doubling_steps_reach_every_offset_exactly():
    """The x pass's shifts sum to k and their subset sums are exactly 0..k, so the min-plus steps find every
    mark within k cells at its own distance and none beyond (k = 11 is the default: 4 steps, not 22 taps)."""
    assert _doubling_steps(11) == [1, 2, 4, 4]
    for k in range(1, 40):
        steps = _doubling_steps(k)
        sums = {0}
        for s in steps:
            sums |= {x + s for x in sums}
        assert sum(steps) == k and sums == set(range(k + 1)) and len(steps) <= math.floor(math.log2(k)) + 2


@pytest.mark.parametrize("inflation", [0.55, 0.3, 0.1])
def test_transform_equals_every_offset_form(inflation):
    """The transform (doubling along x, every offset along y) equals the plain truncated separable form
    min over |dx|, |dy| <= k of mark + dx^2 + dy^2 exactly, eager bytes, compiled bytes and compiled floats,
    on random marks dense and sparse, at the region's edges too."""
    args = (5.0, 0.05, inflation, 0.05, 3.0, 2.5, 1.5, torch.device("cpu"), torch.float32)
    eager, compiled = LocalCostmap(*args), LocalCostmap(*args, compile=True)
    other = LocalCostmap(*args, compile=True)  # the other grid dtype of the compiled transform
    other.grid_dtype = torch.float32 if compiled.grid_dtype == torch.uint8 else torch.uint8
    q, k = eager.q, eager.k
    n = 2 * (q + k) + 1
    g = torch.Generator().manual_seed(7)
    density = torch.tensor([0.002, 0.02, 0.2]).repeat_interleave(2).view(-1, 1, 1)
    marked = torch.rand(6, n, n, generator=g) < density
    marked[0, :, 0] = marked[0, -1, :] = True  # marks along two edges
    base = torch.where(marked, 0, _NONE)
    want = base[:, :, k:k + 2 * q + 1].long()
    for dx in range(1, k + 1):
        want = torch.minimum(want, torch.minimum(base[:, :, k + dx:k + dx + 2 * q + 1],
                                                 base[:, :, k - dx:k - dx + 2 * q + 1]).long() + dx * dx)
    want = want.clamp(max=k * k + 1)
    rows = want[:, k:k + 2 * q + 1]
    for dy in range(1, k + 1):
        rows = torch.minimum(rows, torch.minimum(want[:, k + dy:k + dy + 2 * q + 1],
                                                 want[:, k - dy:k - dy + 2 * q + 1]) + dy * dy)
    for lc in (eager, compiled, other):
        got = lc._transform(base.to(lc.grid_dtype))
        assert got.dtype == lc.grid_dtype and torch.equal(got.long(), rows)
    assert (rows == 0).any() and (rows > k * k).any() and ((rows > 0) & (rows <= k * k)).any()


def test_config_validation():
    with pytest.raises(ValueError, match="planner.costmap"):
        PlannerConfig(costmap="voxel").validate()
    with pytest.raises(ValueError, match="planner.costmap_resolution"):
        PlannerConfig(costmap_resolution=0.0).validate()
