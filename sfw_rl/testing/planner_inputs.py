"""Random valid planner states and weights, shared by the planner tests and ``python -m sfw_rl.bench planner``
(decisions/s of the batched planner and of the scalar reference). States are random robot poses in free space of
the default world with real LiDAR scans (walls and people), up to ``people`` perceived pedestrians
around the robot, and a waypoint 2 m away.
"""

from __future__ import annotations

import math

import torch

from sfw_rl.planner.config import PlannerConfig
from sfw_rl.planner.perception import PlannerInput, filter_people_points, select_laser_points
from sfw_rl.sim import lidar
from sfw_rl.sim.maps import WorldTensors


def _free_points(wt: WorldTensors, n: int, clearance: float, g: torch.Generator,
                 dtype: torch.dtype) -> torch.Tensor:
    """``n`` uniform points of the map with at least ``clearance`` to every obstacle (rejection sampling)."""
    x0, y0, x1, y1 = wt.bounds
    out = []
    while sum(len(o) for o in out) < n:
        u = torch.rand(4 * n + 64, 2, generator=g, dtype=torch.float64)
        xy = torch.stack((x0 + (x1 - x0) * u[:, 0], y0 + (y1 - y0) * u[:, 1]), -1).to(wt.distance.device)
        ok = wt.distance_at(xy.to(wt.distance.dtype)) > clearance
        out.append(xy[ok].cpu())
    return torch.cat(out)[:n].to(dtype)


def random_inputs(wt: WorldTensors, batch: int, people: int, cfg: PlannerConfig, seed: int = 0,
                  beams: int = 360, dtype: torch.dtype = torch.float32, min_people: int = 0,
                  near_goal_fraction: float = 0.2) -> PlannerInput:
    """``batch`` random planner inputs: robot in free space with random (v, w), ``min_people``..``people``
    perceived people 0.8-5 m around it (not touching it), a waypoint 2 m away in a random direction
    within 90 degrees of the heading, a goal far away (or, for ``near_goal_fraction`` of the rows, within
    the approach distance), and a LiDAR scan of walls and people processed as :func:`perceive` does."""
    g = torch.Generator().manual_seed(seed)
    dev = wt.distance.device
    rand = lambda *s: torch.rand(*s, generator=g, dtype=torch.float64).to(dtype)  # noqa: E731
    xy = _free_points(wt, batch, cfg.robot_radius + 0.1, g, dtype)
    yaw = (rand(batch) * 2 - 1) * math.pi
    vel = torch.stack((rand(batch) * cfg.v_max, (rand(batch) * 2 - 1) * cfg.w_max), -1)
    ang = yaw + (rand(batch) - 0.5) * math.pi
    direction = torch.stack((torch.cos(ang), torch.sin(ang)), -1)
    waypoint = xy + cfg.wp_tolerance * direction
    near = rand(batch) < near_goal_fraction
    goal_dist = torch.where(near, rand(batch) * cfg.approach_distance, 8.0 + rand(batch))
    goal = xy + goal_dist.unsqueeze(-1) * direction
    waypoint = torch.where(near.unsqueeze(-1) & (goal_dist.unsqueeze(-1) < cfg.wp_tolerance), goal, waypoint)

    count = torch.randint(min_people, people + 1, (batch,), generator=g)
    mask = torch.arange(people).unsqueeze(0) < count.unsqueeze(1)
    # each person at the first of ``tries`` random spots 0.8-5 m away that is free and on the map, so the
    # rows really hold ``count`` perceived people (a slot with no free spot stays empty)
    tries = 16
    r = 0.8 + 4.2 * rand(batch, people, tries)
    a = rand(batch, people, tries) * 2 * math.pi
    spots = xy.view(batch, 1, 1, 2) + r.unsqueeze(-1) * torch.stack((torch.cos(a), torch.sin(a)), -1)
    free = (wt.distance_at(spots.to(dev, wt.distance.dtype)) > cfg.people_radius * 0.6).cpu()
    free = free & wt.inside_bounds(spots)
    first = torch.where(free, torch.arange(tries), torch.full_like(free, tries, dtype=torch.long)).amin(-1)
    ppos = spots.gather(2, first.clamp(max=tries - 1).view(batch, people, 1, 1).expand(batch, people, 1, 2))
    ppos = ppos.squeeze(2)
    mask = mask & (first < tries)
    speed = 0.6 * rand(batch, people)
    head = rand(batch, people) * 2 * math.pi
    pvel = speed.unsqueeze(-1) * torch.stack((torch.cos(head), torch.sin(head)), -1)
    radius = torch.full((batch, people), cfg.people_radius, dtype=dtype)

    pose = torch.cat((xy, yaw.unsqueeze(-1)), -1)
    pose, vel, waypoint, goal, ppos, pvel, mask, radius = (
        t.to(dev) for t in (pose, vel, waypoint, goal, ppos, pvel, mask, radius))
    angles = lidar.beam_angles(beams, dev, wt.distance.dtype)
    ranges = lidar.scan(pose.to(wt.distance.dtype), wt.segments, wt.circles, ppos.to(wt.distance.dtype),
                        radius.to(wt.distance.dtype), mask, angles, cfg.laser_range)
    scan_pts, scan_hit = lidar.points(pose.to(ranges.dtype), ranges, angles, cfg.laser_range)
    scan_pts = scan_pts.to(dtype)
    pts, hit = select_laser_points(scan_pts, scan_hit, cfg.laser_stride)
    if cfg.filter_people_points:
        hit = filter_people_points(pts, hit, ppos, mask, radius)
    return PlannerInput(pose=pose, vel=vel, waypoint=waypoint, goal=goal, people_pos=ppos, people_vel=pvel,
                        people_mask=mask, people_radius=radius, laser_points=pts, laser_mask=hit,
                        scan_points=scan_pts, scan_mask=scan_hit)


def random_weights(batch: int, seed: int = 0, dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """Weights drawn uniformly from the paper's SFW-SAC ranges [w_d, w_h, w_v, w_o, w_s]."""
    g = torch.Generator().manual_seed(seed)
    low = torch.tensor([0.1, 0.1, 0.1, 0.5, 0.5], dtype=torch.float64)
    high = torch.tensor([1.5, 1.0, 1.0, 3.0, 3.0], dtype=torch.float64)
    return (low + (high - low) * torch.rand(batch, 5, generator=g, dtype=torch.float64)).to(dtype)
