"""Social Force Model (lightsfm conventions) and the SFW "social work", batched.

One module for both users: the simulator moves pedestrians with these forces, and the SFW planner
predicts pedestrians and scores candidate trajectories with the same functions, so the two can never
drift apart. All functions take tensors with arbitrary leading batch dims ``[...]`` and never loop in
Python. Formulas: lightsfm's conventions (docs/planner.md).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import torch
from torch import Tensor

from .geometry import wrap_angle

OBSTACLE_MODES = ("sum", "mean", "nearest")
_TINY = 1e-9


@dataclass(frozen=True)
class SFMParams:
    """SFM constants; defaults from lightsfm (docs/model.md section 1)."""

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


def goal_force_xy(px: Tensor, py: Tensor, vx: Tensor, vy: Tensor, gx: Tensor, gy: Tensor,
                  desired_speed: Tensor | float, p: SFMParams) -> tuple[Tensor, Tensor]:
    """Force (fx, fy) toward the goal (gx, gy), per axis; inside ``goal_radius`` it only damps."""
    dx, dy = gx - px, gy - py
    dist = torch.sqrt(dx * dx + dy * dy + _TINY * _TINY)
    k = p.goal_weight / p.relaxation_time
    scale = desired_speed / dist
    outside = dist > p.goal_radius
    fx = torch.where(outside, k * (scale * dx - vx), -vx / p.relaxation_time)
    fy = torch.where(outside, k * (scale * dy - vy), -vy / p.relaxation_time)
    return fx, fy


def goal_force(pos: Tensor, vel: Tensor, goal: Tensor, desired_speed: Tensor, p: SFMParams) -> Tensor:
    """Force toward ``goal`` [...,2]; inside ``goal_radius`` it only damps the velocity."""
    fx, fy = goal_force_xy(pos[..., 0], pos[..., 1], vel[..., 0], vel[..., 1], goal[..., 0], goal[..., 1],
                           desired_speed, p)
    return torch.stack((fx, fy), -1)


def social_geometry(dx: Tensor, dy: Tensor, dvx: Tensor, dvy: Tensor, p: SFMParams) -> tuple[Tensor, ...]:
    """The epsilon-free part of the Moussaid force on an agent from a source, per axis.

    ``(dx, dy)`` = source position - agent position, ``(dvx, dvy)`` = agent velocity - source velocity.
    Returns ``(base, b, theta, tx, ty)``: ``-d / B``, the interaction range ``B = gamma |D|``, the angle from
    the interaction direction ``t`` to the source direction ``e`` (one atan2 of cross and dot), and ``t``.
    Split from :func:`social_force_from_geometry` so one geometry serves several epsilons, and so both
    members of a pair can share it: swapping agent and source negates every input, which leaves ``d``,
    ``B`` and ``theta`` unchanged and negates ``t``, so the force is exactly antisymmetric.
    """
    d = torch.sqrt(dx * dx + dy * dy + _TINY * _TINY)
    ex, ey = dx / d, dy / d
    Dx, Dy = p.lambda_ * dvx + ex, p.lambda_ * dvy + ey
    D_norm = torch.sqrt(Dx * Dx + Dy * Dy + _TINY * _TINY)
    tx, ty = Dx / D_norm, Dy / D_norm
    b = p.gamma * D_norm
    theta = torch.atan2(tx * ey - ty * ex, tx * ex + ty * ey)
    return -d / b, b, theta, tx, ty


def social_force_from_geometry(geometry: tuple[Tensor, ...], p: SFMParams, epsilon: float) -> tuple[Tensor, Tensor]:
    """Force (fx, fy) on the agent of :func:`social_geometry` with side preference ``epsilon``."""
    base, b, theta, tx, ty = geometry
    theta = wrap_angle(theta + epsilon * b) if epsilon else theta
    f_v = -torch.exp(base - (p.n_prime * b * theta) ** 2)
    f_t = -torch.sign(theta) * torch.exp(base - (p.n * b * theta) ** 2)
    a = p.social_weight
    return a * (f_v * tx - f_t * ty), a * (f_v * ty + f_t * tx)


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
    dvel = vel.unsqueeze(-2) - src_vel.unsqueeze(-3)
    geometry = social_geometry(diff[..., 0], diff[..., 1], dvel[..., 0], dvel[..., 1], p)
    fx, fy = social_force_from_geometry(geometry, p, eps)
    return torch.stack((fx, fy), -1)


@functools.lru_cache(maxsize=64)
def upper_pairs(n: int, device: torch.device | str = "cpu") -> tuple[Tensor, Tensor, Tensor]:
    """Index pairs ``i < j`` of ``n`` agents and the [Q,n] incidence matrix (+1 at i, -1 at j) that adds
    each pair's force to ``i`` and subtracts it from ``j`` (Newton's third law of this model). Cached:
    callers build it once per agent count and never write to it."""
    i, j = torch.triu_indices(n, n, offset=1, device=device)
    incidence = torch.zeros(i.numel(), n, device=device)
    q = torch.arange(i.numel(), device=device)
    incidence[q, i] = 1.0
    incidence[q, j] = -1.0
    return i, j, incidence


def mutual_social_force(px: Tensor, py: Tensor, vx: Tensor, vy: Tensor, mask: Tensor, p: SFMParams,
                        pairs: tuple[Tensor, Tensor, Tensor] | None = None, pair_valid: Tensor | None = None,
                        agents_first: bool = False) -> tuple[Tensor, Tensor]:
    """Sum of the social forces (fx, fy) on each agent from the other valid agents (``mask``), in the layout
    of the inputs: [..., N], or [N, ...] with ``agents_first``.

    Each unordered pair is evaluated once (the force is antisymmetric, see :func:`social_geometry`):
    N(N-1)/2 evaluations instead of N^2, accumulated with one small matmul. ``pair_valid`` (0/1 floats,
    :func:`pair_validity`, the pairs where the agents are) replaces the per-pair gather of ``mask`` where
    the caller steps the same people many times: compiled for a CPU, gathering bools costs an
    element-by-element conversion.

    ``agents_first`` (the planner's people [P, B, K] of B rows x K candidates): each operand of a pair is a
    whole contiguous [B, K] slab, so a compiled kernel runs one flat vector loop over the pairs' formulas, and
    the accumulation is one wide matmul ([N, Q] x [Q, B K]) instead of B K skinny ones.
    """
    dim = 0 if agents_first else -1
    n = px.shape[dim]
    if n < 2:
        return torch.zeros_like(px), torch.zeros_like(py)
    i, j, incidence = pairs if pairs is not None else upper_pairs(n, px.device)

    def pick(t: Tensor, idx: Tensor) -> Tensor:
        return torch.index_select(t, dim, idx)

    geometry = social_geometry(pick(px, j) - pick(px, i), pick(py, j) - pick(py, i),
                               pick(vx, i) - pick(vx, j), pick(vy, i) - pick(vy, j), p)
    fx, fy = social_force_from_geometry(geometry, p, p.epsilon)
    if pair_valid is None:
        pair_valid = pair_validity(mask, (i, j, incidence), fx.dtype, agents_first)
    both = pair_valid > 0
    zero = torch.zeros_like(fx)
    fx, fy = torch.where(both, fx, zero), torch.where(both, fy, zero)
    inc = incidence if incidence.dtype == px.dtype else incidence.to(px.dtype)
    if agents_first:  # [Q, ...] -> [N, ...]
        inc_t = inc.t()
        return ((inc_t @ fx.reshape(fx.shape[0], -1)).view(n, *fx.shape[1:]),
                (inc_t @ fy.reshape(fy.shape[0], -1)).view(n, *fy.shape[1:]))
    return fx @ inc, fy @ inc


def pair_validity(mask: Tensor, pairs: tuple[Tensor, Tensor, Tensor], dtype: torch.dtype,
                  agents_first: bool = False) -> Tensor:
    """Whether both agents of each pair of :func:`upper_pairs` are valid, as 0/1 ``dtype``
    (``mutual_social_force``'s ``pair_valid``): [..., N] -> [..., N(N-1)/2], or [N, ...] -> [N(N-1)/2, ...]
    with ``agents_first``."""
    i, j, _ = pairs
    dim = 0 if agents_first else -1
    return (torch.index_select(mask, dim, i) & torch.index_select(mask, dim, j)).to(dtype)


def obstacle_force_xy(x: Tensor, y: Tensor, radius: Tensor | float, ptx: Tensor, pty: Tensor,
                      mask: Tensor | None, p: SFMParams, mode: str | None = None) -> tuple[Tensor, Tensor]:
    """Repulsion (fx, fy) [...] of agents at (x, y) [...] from obstacle points (ptx, pty) [...,K], valid
    where ``mask`` [...,K]; the per-axis form keeps the [...,K] temporaries to a handful.

    ``mode``: ``sum`` (current lightsfm), ``mean`` (older lightsfm, what the paper's planner used) or
    ``nearest`` (only the closest point).
    """
    mode = p.obstacle_mode if mode is None else mode
    dx = x.unsqueeze(-1) - ptx
    dy = y.unsqueeze(-1) - pty
    dist = torch.sqrt(dx * dx + dy * dy + _TINY * _TINY)
    r = radius.unsqueeze(-1) if isinstance(radius, Tensor) else radius
    if mode == "nearest":
        far = torch.full_like(dist, float("inf"))
        nearest = (dist if mask is None else torch.where(mask, dist, far)).argmin(-1, keepdim=True)
        pick = torch.arange(dist.shape[-1], device=dist.device) == nearest
        mask = pick if mask is None else mask & pick
    coef = p.obstacle_weight * torch.exp((r - dist) / p.obstacle_sigma) / dist
    if mask is not None:
        coef = torch.where(mask, coef, torch.zeros_like(coef))
    fx, fy = (coef * dx).sum(-1), (coef * dy).sum(-1)
    if mode == "mean":
        if mask is None:
            count = float(dist.shape[-1])
        else:
            count = mask.sum(-1).clamp(min=1).to(fx.dtype)
        fx, fy = fx / count, fy / count
    return fx, fy


def obstacle_force(
    pos: Tensor,
    radius: Tensor | float,
    points: Tensor,
    mask: Tensor | None,
    p: SFMParams,
    mode: str | None = None,
) -> Tensor:
    """:func:`obstacle_force_xy` for stacked positions ``pos`` [...,2] and points [...,K,2] -> [...,2]."""
    fx, fy = obstacle_force_xy(pos[..., 0], pos[..., 1], radius, points[..., 0], points[..., 1], mask, p, mode)
    return torch.stack((fx, fy), -1)


def social_work(robot_social: Tensor, robot_obstacle: Tensor, people_from_robot: Tensor,
                people_mask: Tensor | None = None) -> Tensor:
    """SFW social work of one step: |F_soc(robot)| + |F_obs(robot)| + sum_i |F_soc(ped_i <- robot)|.

    ``robot_social``/``robot_obstacle`` [...,2]; ``people_from_robot`` [...,P,2]; mask [...,P].
    """
    per_person = _norm(people_from_robot) - _TINY
    if people_mask is not None:
        per_person = torch.where(people_mask, per_person, torch.zeros_like(per_person))
    return (_norm(robot_social) - _TINY) + (_norm(robot_obstacle) - _TINY) + per_person.sum(-1)


def robot_on_people_xy(x: Tensor, y: Tensor, rvx: Tensor, rvy: Tensor, px: Tensor, py: Tensor, vx: Tensor,
                       vy: Tensor, mask: Tensor, p: SFMParams, work_epsilon: float | None = None,
                       people_first: bool = False) -> tuple[Tensor, Tensor, Tensor | None, Tensor | None]:
    """Social force of the robot at (x, y) [...] with world velocity (rvx, rvy) on each person [...,P]
    ([P, ...] with ``people_first``), zero where ``mask`` is False, from one geometry: (fx, fy) with the side
    preference ``p.epsilon`` (the robot itself feels exactly the negation, see :func:`social_geometry`) and,
    if ``work_epsilon`` is given, (wx, wy) with that epsilon (the social work's force on people)."""
    d = 0 if people_first else -1
    geometry = social_geometry(x.unsqueeze(d) - px, y.unsqueeze(d) - py, vx - rvx.unsqueeze(d),
                               vy - rvy.unsqueeze(d), p)
    zero = torch.zeros_like(geometry[0])
    fx, fy = social_force_from_geometry(geometry, p, p.epsilon)
    fx, fy = torch.where(mask, fx, zero), torch.where(mask, fy, zero)
    if work_epsilon is None:
        return fx, fy, None, None
    if work_epsilon == p.epsilon:
        return fx, fy, fx, fy
    wx, wy = social_force_from_geometry(geometry, p, work_epsilon)
    return fx, fy, torch.where(mask, wx, zero), torch.where(mask, wy, zero)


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
    fx, fy, wx, wy = robot_on_people_xy(robot_pos[..., 0], robot_pos[..., 1], robot_vel[..., 0], robot_vel[..., 1],
                                        people_pos[..., 0], people_pos[..., 1], people_vel[..., 0],
                                        people_vel[..., 1], people_mask, p, p.work_people_epsilon)
    robot_social = torch.stack((-fx.sum(-1), -fy.sum(-1)), -1)  # the robot feels the negation
    from_robot = torch.stack((wx, wy), -1)
    robot_obs = obstacle_force(robot_pos, robot_radius, obstacle_points, obstacle_mask, p)
    work = social_work(robot_social, robot_obs, from_robot, people_mask)
    return robot_social, robot_obs, from_robot, work
