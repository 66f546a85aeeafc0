"""Social Force Model (lightsfm conventions) and the SFW "social work", batched.

One module for both users: the simulator moves pedestrians with these forces, and the SFW planner
predicts pedestrians and scores candidate trajectories with the same functions, so the two can never
drift apart. All functions take tensors with arbitrary leading batch dims ``[...]`` and never loop in
Python. Formulas: ``shared/reference/sfw-reference.md`` section 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

OBSTACLE_MODES = ("sum", "mean", "nearest")
_TINY = 1e-9


@dataclass(frozen=True)
class SFMParams:
    """SFM constants; defaults from lightsfm (reference section 1)."""

    goal_weight: float = 2.0  # w_g
    relaxation_time: float = 0.5  # tau, seconds
    goal_radius: float = 0.3  # inside it the goal force only brakes
    obstacle_weight: float = 10.0  # w_o
    obstacle_sigma: float = 0.2  # sigma_o, metres
    obstacle_mode: str = "sum"  # sum | mean | nearest over obstacle points
    social_weight: float = 2.1  # A
    lambda_: float = 2.0
    gamma: float = 0.35
    n: float = 2.0
    n_prime: float = 3.0
    epsilon: float = 0.005  # side preference of the robot's own social force
    # epsilon of the force the robot exerts on each person inside the social-work term; the reference
    # test vectors (section 1) compute that term without side preference
    work_people_epsilon: float = 0.0

    def __post_init__(self) -> None:
        if self.obstacle_mode not in OBSTACLE_MODES:
            raise ValueError(f"sfm.obstacle_mode: expected one of {OBSTACLE_MODES}, got {self.obstacle_mode!r}")
        if self.relaxation_time <= 0:
            raise ValueError(f"sfm.relaxation_time: must be > 0, got {self.relaxation_time}")


def _norm(x: Tensor, dim: int = -1, keepdim: bool = False) -> Tensor:
    # sqrt of (sum + tiny) keeps gradients and values finite for coincident points
    return torch.sqrt((x * x).sum(dim, keepdim=keepdim) + _TINY * _TINY)


def wrap_angle(a: Tensor) -> Tensor:
    """Wrap to (-pi, pi]."""
    return torch.remainder(a + math.pi, 2 * math.pi) - math.pi


def goal_force(pos: Tensor, vel: Tensor, goal: Tensor, desired_speed: Tensor, p: SFMParams) -> Tensor:
    """Force toward ``goal`` [...,2]; inside ``goal_radius`` it only damps the velocity."""
    diff = goal - pos
    dist = _norm(diff, keepdim=True)
    v0 = desired_speed.unsqueeze(-1)
    toward = p.goal_weight * (v0 * diff / dist - vel) / p.relaxation_time
    brake = -vel / p.relaxation_time
    return torch.where(dist > p.goal_radius, toward, brake)


def social_force_pairs(
    pos: Tensor,
    vel: Tensor,
    src_pos: Tensor,
    src_vel: Tensor,
    p: SFMParams,
    epsilon: float | None = None,
) -> Tensor:
    """Moussaid social force on each agent ``pos`` [...,N,2] from each source [...,M,2] -> [...,N,M,2].

    Pairs are not masked here; the caller zeroes invalid pairs (padding, self-pairs) with a mask, which
    keeps this function a pure formula that the planner can call on predicted states.
    """
    eps = p.epsilon if epsilon is None else epsilon
    diff = src_pos.unsqueeze(-3) - pos.unsqueeze(-2)  # r_i - r_p  [...,N,M,2]
    d = _norm(diff)
    e = diff / d.unsqueeze(-1)
    D = p.lambda_ * (vel.unsqueeze(-2) - src_vel.unsqueeze(-3)) + e
    D_norm = _norm(D)
    t = D / D_norm.unsqueeze(-1)
    B = p.gamma * D_norm
    # angle(e) - angle(t), wrapped, with one atan2: atan2(cross(t, e), dot(t, e))
    theta = torch.atan2(t[..., 0] * e[..., 1] - t[..., 1] * e[..., 0], (t * e).sum(-1))
    theta = wrap_angle(theta + eps * B)
    base = -d / B
    f_v = -torch.exp(base - (p.n_prime * B * theta) ** 2)
    f_t = -torch.sign(theta) * torch.exp(base - (p.n * B * theta) ** 2)
    normal = torch.stack((-t[..., 1], t[..., 0]), dim=-1)
    return p.social_weight * (f_v.unsqueeze(-1) * t + f_t.unsqueeze(-1) * normal)


def obstacle_force(
    pos: Tensor,
    radius: Tensor | float,
    points: Tensor,
    mask: Tensor | None,
    p: SFMParams,
    mode: str | None = None,
) -> Tensor:
    """Repulsion of agents ``pos`` [...,2] from obstacle points [...,K,2] (valid where ``mask`` [...,K]).

    ``mode``: ``sum`` (current lightsfm), ``mean`` (older lightsfm, what the paper's planner used) or
    ``nearest`` (only the closest point).
    """
    mode = p.obstacle_mode if mode is None else mode
    # per-axis differences [...,K] and one reduction over the last axis: no [...,K,2] temporaries
    dx = pos[..., 0:1] - points[..., 0]
    dy = pos[..., 1:2] - points[..., 1]
    dist = torch.sqrt(dx * dx + dy * dy + _TINY * _TINY)
    r = radius.unsqueeze(-1) if isinstance(radius, Tensor) else radius
    mag = p.obstacle_weight * torch.exp(-(dist - r) / p.obstacle_sigma)
    if mode == "nearest":
        far = torch.full_like(dist, float("inf"))
        nearest = (dist if mask is None else torch.where(mask, dist, far)).argmin(-1, keepdim=True)
        pick = torch.arange(dist.shape[-1], device=pos.device) == nearest
        mask = pick if mask is None else mask & pick
    if mask is not None:
        mag = torch.where(mask, mag, torch.zeros_like(mag))
    coef = mag / dist
    total = torch.stack(((coef * dx).sum(-1), (coef * dy).sum(-1)), -1)
    if mode == "mean":
        count = dist.shape[-1] if mask is None else mask.sum(-1, keepdim=True).clamp(min=1)
        total = total / (count if isinstance(count, int) else count.to(total.dtype))
    return total


def social_work(robot_social: Tensor, robot_obstacle: Tensor, people_from_robot: Tensor,
                people_mask: Tensor | None = None) -> Tensor:
    """SFW social work of one step: |F_soc(robot)| + |F_obs(robot)| + sum_i |F_soc(ped_i <- robot)|.

    ``robot_social``/``robot_obstacle`` [...,2]; ``people_from_robot`` [...,P,2]; mask [...,P].
    """
    per_person = _norm(people_from_robot) - _TINY
    if people_mask is not None:
        per_person = torch.where(people_mask, per_person, torch.zeros_like(per_person))
    return (_norm(robot_social) - _TINY) + (_norm(robot_obstacle) - _TINY) + per_person.sum(-1)


def robot_interaction(
    robot_pos: Tensor,
    robot_vel: Tensor,
    robot_radius: float,
    people_pos: Tensor,
    people_vel: Tensor,
    people_mask: Tensor,
    obstacle_points: Tensor,
    obstacle_mask: Tensor | None,
    p: SFMParams,
) -> tuple[Tensor, Tensor, Tensor, Tensor]:
    """Forces between the robot and people, and the social work they add up to.

    Returns (robot social force [...,2], robot obstacle force [...,2], force on each person from the
    robot [...,P,2], social work [...]). ``robot_vel`` is the world-frame velocity vector (the reference
    passed the robot-frame one, a defect fixed here).
    """
    on_robot = social_force_pairs(robot_pos.unsqueeze(-2), robot_vel.unsqueeze(-2), people_pos, people_vel, p)
    on_robot = torch.where(people_mask.unsqueeze(-1), on_robot.squeeze(-3), torch.zeros_like(people_pos))
    robot_social = on_robot.sum(-2)
    from_robot = social_force_pairs(
        people_pos, people_vel, robot_pos.unsqueeze(-2), robot_vel.unsqueeze(-2), p, p.work_people_epsilon
    )
    from_robot = torch.where(people_mask.unsqueeze(-1), from_robot.squeeze(-2), torch.zeros_like(people_pos))
    robot_obs = obstacle_force(robot_pos, robot_radius, obstacle_points, obstacle_mask, p)
    work = social_work(robot_social, robot_obs, from_robot, people_mask)
    return robot_social, robot_obs, from_robot, work
