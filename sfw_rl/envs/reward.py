"""The paper's reward (section 3.2), term by term, so each term can be logged on its own."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from sfw_rl.sim.geometry import wrap_angle

from .config import RewardConfig

TERMS = ("r_d", "r_h", "r_v", "r_o", "r_p", "r_s", "r_event")


def reward_terms(cfg: RewardConfig, prev_local_dist: Tensor, local_dist: Tensor, pose: Tensor,
                 local_goal: Tensor, v: Tensor, v_max: float, lidar_min: Tensor, lidar_max: float,
                 person_dist: Tensor, social_work: Tensor, collided: Tensor, reached: Tensor,
                 timed_out: Tensor) -> dict[str, Tensor]:
    """Weighted reward terms [B] (already multiplied by their coefficients) and their sum ``reward``.

    ``person_dist`` is the distance to the closest person (inf when nobody is around); only people within
    ``cfg.person_range`` count in ``r_p``. ``social_work`` is the work the caller chose to score
    (with or without the robot's obstacle force, ``cfg.social_obstacle``).
    """
    to_wp = local_goal - pose[:, :2]
    phi = wrap_angle(torch.atan2(to_wp[:, 1], to_wp[:, 0]) - pose[:, 2])
    r_p = torch.where(person_dist <= cfg.person_range, (1.0 / person_dist.clamp(min=1e-3)).clamp(max=cfg.proximity_cap),
                      torch.zeros_like(person_dist))
    terms = {
        "r_d": cfg.c_d * (prev_local_dist - local_dist),
        "r_h": cfg.c_h * (1 - 2 * torch.sqrt((phi / math.pi).abs())),
        "r_v": cfg.c_v * (v - v_max) / v_max,
        "r_o": cfg.c_o * (lidar_min.clamp(max=lidar_max) - lidar_max) / lidar_max,
        "r_p": -cfg.c_p * r_p,
        "r_s": -cfg.c_s * (cfg.social_scale * social_work).clamp(max=cfg.social_cap),
    }
    event = torch.zeros_like(local_dist)
    event = torch.where(reached & ~collided, event + cfg.goal_bonus, event)
    event = torch.where(timed_out & ~collided & ~reached, event + cfg.timeout_penalty, event)
    terms["r_event"] = event
    shaped = sum(terms[k] for k in TERMS[:-1])
    # a collision replaces the step's reward by the collision reward (terminal)
    terms["reward"] = torch.where(collided, torch.full_like(event, cfg.collision), shaped + event)
    return terms
