"""The agent's 59-value observation (paper section 3.3) and its normalised copy for the networks.

Layout: goal angle and distance (robot frame, polar) [2], previous weights [5], the 4 closest people
within range as (angle, distance, speed, orientation) in the robot frame, padded at the range [16]
(a standing person's orientation is 0),
36 min-pooled LiDAR sectors saturated at 3 m [36].
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from sfw_rl.sim.sfm import wrap_angle

OBS_SIZE = 59
STANDING_SPEED = 1e-3  # m/s: slower people count as standing (orientation 0)


def observe(pose: Tensor, goal: Tensor, prev_weights: Tensor, people_pos: Tensor, people_vel: Tensor,
            people_mask: Tensor, sectors: Tensor, k: int, people_range: float) -> Tensor:
    """Raw observation [B,59] (angles in radians, distances in metres)."""
    b = pose.shape[0]
    yaw = pose[:, 2]
    to_goal = goal - pose[:, :2]
    goal_angle = wrap_angle(torch.atan2(to_goal[:, 1], to_goal[:, 0]) - yaw)
    goal_dist = torch.linalg.vector_norm(to_goal, dim=-1)

    rel = people_pos - pose[:, None, :2]
    dist = torch.linalg.vector_norm(rel, dim=-1)
    seen = people_mask & (dist < people_range)
    dist_sorted = torch.where(seen, dist, torch.full_like(dist, float("inf")))
    p = people_pos.shape[1]
    if p < k:  # fewer slots than observed people: pad with empty slots
        pad = k - p
        dist_sorted = torch.cat((dist_sorted, torch.full((b, pad), float("inf"), device=pose.device)), 1)
        rel = torch.cat((rel, torch.zeros(b, pad, 2, device=pose.device)), 1)
        people_vel = torch.cat((people_vel, torch.zeros(b, pad, 2, device=pose.device)), 1)
    order = dist_sorted.argsort(dim=1)[:, :k]
    d = dist_sorted.gather(1, order)
    present = torch.isfinite(d)
    r = rel.gather(1, order.unsqueeze(-1).expand(b, k, 2))
    v = people_vel.gather(1, order.unsqueeze(-1).expand(b, k, 2))
    angle = wrap_angle(torch.atan2(r[..., 1], r[..., 0]) - yaw[:, None])
    speed = torch.linalg.vector_norm(v, dim=-1)
    # a standing person has no heading: 0, not atan2(0, 0) - yaw (which would feed the robot's own yaw back)
    orient = torch.where(speed > STANDING_SPEED, wrap_angle(torch.atan2(v[..., 1], v[..., 0]) - yaw[:, None]),
                         torch.zeros_like(speed))
    zero = torch.zeros_like(d)
    people = torch.stack((torch.where(present, angle, zero), torch.where(present, d, zero + people_range),
                          torch.where(present, speed, zero), torch.where(present, orient, zero)), -1)
    return torch.cat((goal_angle[:, None], goal_dist[:, None], prev_weights, people.reshape(b, -1), sectors), dim=-1)


def normalise(obs: Tensor, weight_low: Tensor, weight_high: Tensor, k: int, people_range: float,
              lidar_range: float, goal_scale: float) -> Tensor:
    """Scale every feature to about [-1, 1] so no input dominates the networks by its units."""
    goal = torch.stack((obs[:, 0] / math.pi, (obs[:, 1] / goal_scale).clamp(max=1.0) * 2 - 1), -1)
    span = (weight_high - weight_low).clamp(min=1e-6)
    weights = 2 * (obs[:, 2:7] - weight_low) / span - 1
    people = obs[:, 7 : 7 + 4 * k].reshape(-1, k, 4)
    people = torch.stack((people[..., 0] / math.pi, people[..., 1] / people_range * 2 - 1,
                          people[..., 2] / 1.5, people[..., 3] / math.pi), -1).reshape(-1, 4 * k)
    lidar = obs[:, 7 + 4 * k :] / lidar_range * 2 - 1
    return torch.cat((goal, weights, people, lidar), -1)
