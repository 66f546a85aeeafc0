"""The agent's observation (paper section 3.3, 59 values) and its normalised copy for the networks.

Layout: goal angle and distance (robot frame, polar) [2], previous weights [5], the 4 closest people
within range as (angle, distance, speed, orientation) in the robot frame, padded at the range [16]
(a standing person's orientation is 0),
36 min-pooled LiDAR sectors saturated at 3 m [36]; then, with ``env.observe_motion`` (the default), the
robot's own motion [3]: forward speed v, turn rate w and the time it has stood still. The paper's 59 values
cannot tell a robot waiting out a deadlock from one about to move; these three can (a stall is the
situation in which changing the weights pays most).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import torch
from torch import Tensor

from sfw_rl.sim.geometry import wrap_angle

OBS_SIZE = 59  # the paper's layout; + MOTION_SIZE with the motion features
MOTION_SIZE = 3
STANDING_SPEED = 1e-3  # m/s: slower people count as standing (orientation 0)


class MotionScale(NamedTuple):
    """Normalisation of the motion features: v / v_max, w / w_max, min(stalled / stall_scale, 1) * 2 - 1."""

    v_max: float
    w_max: float
    stall_scale: float


def observation_size(people: int, sectors: int, motion: bool) -> int:
    """Length of the observation for ``people`` observed people and ``sectors`` LiDAR sectors."""
    return 2 + 5 + 4 * people + sectors + (MOTION_SIZE if motion else 0)


def observe(pose: Tensor, goal: Tensor, prev_weights: Tensor, people_pos: Tensor, people_vel: Tensor,
            people_mask: Tensor, sectors: Tensor, k: int, people_range: float,
            motion: Tensor | None = None) -> Tensor:
    """Raw observation [B,N] (angles in radians, distances in metres); ``motion`` [B,3] = (v m/s, w rad/s,
    seconds stood still) is appended when given."""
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
    parts = [goal_angle[:, None], goal_dist[:, None], prev_weights, people.reshape(b, -1), sectors]
    if motion is not None:
        parts.append(motion)
    return torch.cat(parts, dim=-1)


def normalise(obs: Tensor, weight_low: Tensor, weight_high: Tensor, k: int, people_range: float,
              lidar_range: float, goal_scale: float, motion: MotionScale | None = None) -> Tensor:
    """Scale every feature to about [-1, 1] so no input dominates the networks by its units; ``motion``
    says the last three values are the motion features, and how to scale them."""
    goal = torch.stack((obs[:, 0] / math.pi, (obs[:, 1] / goal_scale).clamp(max=1.0) * 2 - 1), -1)
    span = (weight_high - weight_low).clamp(min=1e-6)
    weights = 2 * (obs[:, 2:7] - weight_low) / span - 1
    people = obs[:, 7 : 7 + 4 * k].reshape(-1, k, 4)
    people = torch.stack((people[..., 0] / math.pi, people[..., 1] / people_range * 2 - 1,
                          people[..., 2] / 1.5, people[..., 3] / math.pi), -1).reshape(-1, 4 * k)
    end = obs.shape[1] - (MOTION_SIZE if motion is not None else 0)
    lidar = obs[:, 7 + 4 * k : end] / lidar_range * 2 - 1
    parts = [goal, weights, people, lidar]
    if motion is not None:
        m = obs[:, end:]
        parts.append(torch.stack((m[:, 0] / motion.v_max, m[:, 1] / motion.w_max,
                                  (m[:, 2] / motion.stall_scale).clamp(0.0, 1.0) * 2 - 1), -1))
    return torch.cat(parts, -1)
