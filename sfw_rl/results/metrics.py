"""Episode metrics (HuNavSim definitions, docs/model.md section 4, its defects fixed), batched over episodes.

Every metric is defined once here so that evaluation, training logs and benchmarks report the same numbers.
All functions take torch tensors on any device, work over ``[N episodes, T steps, P people]`` without
Python loops, and honour a per-step validity mask so that episodes of different lengths can share a batch.

Conventions (the evaluation code relies on them):

- Invalid (``valid=False``) steps are dropped as if never recorded: the valid steps of each episode are
  moved to the front, keeping their order, and recorded step ``k`` of an episode is at time ``k * dt``
  (step 0 is the initial state at t = 0, so time to goal = ``dt`` x the index of the first arrival step).
  Differences (path, heading, acceleration, jerk) are taken between consecutive recorded steps.
- Metrics run over every recorded step, so the simulator should stop recording (or mark ``valid=False``)
  once an episode has terminated; otherwise e.g. idle steps at the goal dilute the average speed.
- ``d_k = max(0, min_a(|x_r - x_a| - r_robot - r_a))`` over the people present at step ``k``. Steps with
  no person present have no ``d_k``: they are left out of the distance and proxemics statistics, whose
  percentages are therefore over the steps with at least one person present (bands sum to 100). An
  episode with no such step gets NaN for them.
- Collisions are events: a robot-person contact (raw gap ``< 0.02`` m, per person) or a wall contact
  (the simulator's flag) counts once per rising edge, however many steps it lasts.
- Undefined values are NaN, never inf: time to goal when the goal is never reached, SW_step without
  ``social_work``, wall collisions without ``wall_collision``, acceleration with < 2 and jerk with < 3
  recorded steps. :func:`aggregate` averages with NaNs ignored.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import torch
import torch.nn.functional as F
from torch import Tensor

from sfw_rl.sim.geometry import wrap_angle
from sfw_rl.sim.sfm import SFMParams, robot_interaction

if TYPE_CHECKING:
    from sfw_rl.envs.rollout import EpisodeBatch

CONTACT_DISTANCE = 0.02  # m; HuNavSim's robot-person collision threshold on the radius-corrected gap
# proxemics band edges on d_k (Hall's spaces as used by HuNavSim): intimate | personal | social | public
PROXEMICS_EDGES = (0.45, 1.2, 3.6)
PROXEMICS_BANDS = ("intimate", "personal", "social", "public")
STOPPED_LINEAR = 0.01  # m/s; |v| below it (and |w| below STOPPED_ANGULAR) counts as not moving
STOPPED_ANGULAR = 0.02  # rad/s

METRIC_KEYS = (
    "success",
    "time_to_goal",
    "path_length",
    "avg_speed",
    "heading_change",
    "sw_step",
    *(f"proxemics_{band}" for band in PROXEMICS_BANDS),
    "person_collisions",
    "wall_collisions",
    "min_dist_people",
    "avg_dist_people",
    "time_not_moving",
    "avg_acceleration",
    "avg_jerk",
    "recoveries",
)


@dataclass
class Trajectories:
    """Recorded episodes, padded to a common length ``T``; ``valid`` marks the recorded steps.

    Shapes: ``valid`` [N,T] bool; ``robot_pose`` [N,T,3] (x, y, yaw); ``robot_vel`` [N,T,2] (v, w);
    ``people_pos``/``people_vel`` [N,T,P,2] world frame; ``people_mask`` [N,T,P] bool (person present);
    ``people_radius`` [N,P]; ``goal`` [N,2]; ``time_limit`` [N] seconds. Optional simulator records:
    ``social_work`` [N,T] per step, ``wall_collision`` [N,T] bool, ``recovery`` [N,T] bool (a nav2-style
    recovery started at that step; ``recoveries`` counts them, 0 without the record), and episode outcome
    overrides ``reached`` / ``collided`` [N] bool (see :func:`compute_metrics`).
    """

    dt: float
    valid: Tensor
    robot_pose: Tensor
    robot_vel: Tensor
    robot_radius: float
    people_pos: Tensor
    people_vel: Tensor
    people_mask: Tensor
    people_radius: Tensor
    goal: Tensor
    goal_tolerance: float
    time_limit: Tensor
    social_work: Tensor | None = None
    wall_collision: Tensor | None = None
    reached: Tensor | None = None
    collided: Tensor | None = None
    recovery: Tensor | None = None

    def __post_init__(self) -> None:
        # shape mistakes would otherwise broadcast silently into wrong numbers
        if self.valid.dim() != 2:
            raise ValueError(f"Trajectories.valid: expected [N,T], got {tuple(self.valid.shape)}")
        n, t = self.valid.shape
        p = self.people_pos.shape[2] if self.people_pos.dim() == 4 else -1
        expected = {
            "robot_pose": (n, t, 3),
            "robot_vel": (n, t, 2),
            "people_pos": (n, t, p, 2),
            "people_vel": (n, t, p, 2),
            "people_mask": (n, t, p),
            "people_radius": (n, p),
            "goal": (n, 2),
            "time_limit": (n,),
            "social_work": (n, t),
            "wall_collision": (n, t),
            "reached": (n,),
            "collided": (n,),
            "recovery": (n, t),
        }
        for name, shape in expected.items():
            value = getattr(self, name)
            if value is not None and tuple(value.shape) != shape:
                raise ValueError(f"Trajectories.{name}: expected shape {shape}, got {tuple(value.shape)}")
        if self.dt <= 0:
            raise ValueError(f"Trajectories.dt: must be > 0, got {self.dt}")


def _gather_steps(x: Tensor, order: Tensor) -> Tensor:
    """Reorder ``x`` [N,T,...] along the step axis by ``order`` [N,T]."""
    index = order.reshape(order.shape + (1,) * (x.dim() - 2)).expand_as(x)
    return torch.gather(x, 1, index)


def _masked_mean(x: Tensor, mask: Tensor, dims: int | tuple[int, ...] = 1) -> Tensor:
    """Mean of ``x`` where ``mask``; NaN where the mask is empty (an undefined mean, not zero)."""
    total = torch.where(mask, x, torch.zeros_like(x)).sum(dims)
    return total / mask.sum(dims).to(x.dtype)


def _first_step(flag: Tensor) -> Tensor:
    """Index of the first True step of ``flag`` [N,T]; ``T`` when there is none."""
    t = flag.shape[1]
    steps = torch.arange(t, device=flag.device).expand_as(flag)
    return torch.where(flag, steps, torch.full_like(steps, t)).amin(1)


def _rising_edges(flag: Tensor) -> Tensor:
    """Number of False->True transitions of ``flag`` [N,T,...] along steps (a contact at step 0 counts)."""
    previous = F.pad(flag[:, :-1], (0, 0) * (flag.dim() - 2) + (1, 0), value=False)
    return (flag & ~previous).flatten(1).sum(1)


def compute_metrics(traj: Trajectories) -> dict[str, Tensor]:
    """Per-episode metrics, name -> [N] float tensor (keys: ``METRIC_KEYS``).

    Success: the goal is reached (robot within ``goal_tolerance`` of it) at a time ``<= time_limit``
    and no collision (person contact or wall flag) happened at or before the arrival step. The
    simulator's ``reached`` override replaces the geometric arrival test (arrival time is then the first
    step within tolerance, else the last recorded step, where the simulator ended the episode); its
    ``collided`` override replaces the collision-before-arrival test. ``success`` is 0/1, so its mean is
    the success rate as a fraction. Proxemics values are percentages (0-100); distances in metres,
    times in seconds, heading change in radians, collisions are event counts.
    """
    valid = traj.valid
    n, t = valid.shape
    dtype = traj.robot_pose.dtype
    nan = torch.full((n,), math.nan, dtype=dtype, device=valid.device)

    # move recorded steps to the front so that padding anywhere behaves as if never recorded
    order = torch.sort((~valid).to(torch.uint8), dim=1, stable=True).indices
    length = valid.sum(1)
    step_valid = torch.arange(t, device=valid.device) < length.unsqueeze(1)
    pose = _gather_steps(traj.robot_pose, order)
    v = _gather_steps(traj.robot_vel[..., 0], order)
    w = _gather_steps(traj.robot_vel[..., 1], order)
    people_pos = _gather_steps(traj.people_pos, order)
    present = _gather_steps(traj.people_mask, order) & step_valid.unsqueeze(-1)
    xy = pose[..., :2]

    # kinematics between consecutive recorded steps
    pair_valid = step_valid[:, 1:]
    path_length = torch.where(pair_valid, (xy[:, 1:] - xy[:, :-1]).norm(dim=-1), 0.0).sum(1)
    turn = wrap_angle(pose[:, 1:, 2] - pose[:, :-1, 2]).abs()
    heading_change = torch.where(pair_valid, turn, 0.0).sum(1)
    accel = (v[:, 1:] - v[:, :-1]) / traj.dt
    jerk = (accel[:, 1:] - accel[:, :-1]) / traj.dt
    stopped = step_valid & (v.abs() < STOPPED_LINEAR) & (w.abs() < STOPPED_ANGULAR)

    # robot-person gaps; absent people and invalid steps never count
    gap = (xy.unsqueeze(2) - people_pos).norm(dim=-1) - traj.robot_radius - traj.people_radius.unsqueeze(1)
    gap = torch.where(present, gap, math.inf)
    has_person = present.any(-1)
    # d_k, inf at steps with nobody present (masked out below, never returned); the padded inf column
    # keeps amin defined when P == 0
    d = F.pad(gap, (0, 1), value=math.inf).amin(-1).clamp(min=0.0)
    band = torch.bucketize(d, torch.tensor(PROXEMICS_EDGES, dtype=dtype, device=d.device), right=True)
    contact = present & (gap < CONTACT_DISTANCE)

    sw = None if traj.social_work is None else _gather_steps(traj.social_work, order).to(dtype)
    wall = None if traj.wall_collision is None else _gather_steps(traj.wall_collision, order) & step_valid
    collision_step = contact.any(-1) if wall is None else contact.any(-1) | wall

    # outcome
    goal_dist = (xy - traj.goal.unsqueeze(1)).norm(dim=-1)
    arrival = _first_step(step_valid & (goal_dist <= traj.goal_tolerance))
    if traj.reached is None:
        reached = arrival < t
    else:
        reached = traj.reached.bool()
        arrival = torch.where(arrival < t, arrival, length - 1)
    if traj.collided is None:
        collided = _first_step(collision_step) <= arrival
    else:
        collided = traj.collided.bool()
    time_to_goal = torch.where(reached, arrival.to(dtype) * traj.dt, math.nan)
    success = reached & ~collided & (time_to_goal <= traj.time_limit)

    metrics = {
        "success": success.to(dtype),
        "time_to_goal": time_to_goal,
        "path_length": path_length,
        "avg_speed": _masked_mean(v.abs(), step_valid),
        "heading_change": heading_change,
        "sw_step": nan if sw is None else _masked_mean(sw, step_valid),
    }
    for i, name in enumerate(PROXEMICS_BANDS):
        metrics[f"proxemics_{name}"] = 100.0 * _masked_mean((band == i).to(dtype), has_person)
    metrics.update(
        person_collisions=_rising_edges(contact).to(dtype),
        wall_collisions=nan if wall is None else _rising_edges(wall).to(dtype),
        min_dist_people=torch.where(has_person.any(1), d.amin(1), math.nan),
        avg_dist_people=_masked_mean(d, has_person),
        time_not_moving=stopped.sum(1).to(dtype) * traj.dt,
        avg_acceleration=_masked_mean(accel.abs(), step_valid[:, 1:]),
        avg_jerk=_masked_mean(jerk.abs(), step_valid[:, 2:]),
        recoveries=(torch.zeros(n, dtype=dtype, device=v.device) if traj.recovery is None
                    else (traj.recovery.bool() & traj.valid).sum(1).to(dtype)),
    )
    return metrics


def aggregate(
    metrics: dict[str, Tensor],
    success_only_keys: tuple[str, ...] = ("time_to_goal", "path_length", "avg_speed", "sw_step"),
) -> dict[str, float]:
    """Average per-episode metrics over episodes, as in the paper's results table.

    ``success_only_keys`` are averaged over successful episodes only (the paper reports time, path,
    speed and SW_step of successful runs, '-' when there is none: NaN here); all other metrics over all
    episodes. NaN entries (undefined for that episode) are ignored; a mean with no defined entry is NaN.
    """
    success = metrics["success"] > 0.5
    out = {}
    for name, values in metrics.items():
        if name in success_only_keys:
            values = torch.where(success, values, math.nan)
        out[name] = torch.nanmean(values.to(torch.float64)).item()
    return out


def social_work_from_trajectories(
    traj: Trajectories, obstacle_points: Tensor, obstacle_mask: Tensor, sfm_params: SFMParams
) -> Tensor:
    """Per-step social work [N,T] recomputed from the trajectories with the planner's own SFM.

    For recordings without the simulator's ``social_work`` (or to check it): calls
    :func:`sfw_rl.sim.sfm.robot_interaction` on every step at once, with the robot's world-frame
    velocity ``v * (cos yaw, sin yaw)``. ``obstacle_points`` [N,T,K,2], ``obstacle_mask`` [N,T,K] are
    the robot's obstacle points per step. Invalid steps get 0.
    """
    yaw = traj.robot_pose[..., 2]
    v = traj.robot_vel[..., 0]
    robot_vel_world = torch.stack((v * torch.cos(yaw), v * torch.sin(yaw)), dim=-1)
    *_, work = robot_interaction(
        traj.robot_pose[..., :2],
        robot_vel_world,
        traj.robot_radius,
        traj.people_pos,
        traj.people_vel,
        traj.people_mask,
        obstacle_points,
        obstacle_mask,
        sfm_params,
    )
    return torch.where(traj.valid, work, 0.0)


def episode_metrics(batch: EpisodeBatch) -> dict[str, Tensor]:
    """Every metric of :data:`METRIC_KEYS` per row [B] of an evaluated, traced batch: the trace's planner
    cycles are the recorded steps, the scene gives the radii and tolerances, and the simulator's own
    outcome flags decide success and collisions. ``time_to_goal`` is the episode time of the rows that
    succeeded (NaN otherwise)."""
    from sfw_rl.planner.recovery import RECOVERY  # the metrics stay importable without the planner

    tr, scene = batch.trace, batch.scene
    if tr is None:
        raise ValueError("episode_metrics: the batch has no trace (build the env with trace=True)")
    rows = lambda x: x.transpose(0, 1)  # noqa: E731 [T,B,...] -> [B,T,...]
    m = compute_metrics(Trajectories(
        dt=scene.planner_period, valid=rows(batch.valid), robot_pose=rows(tr.pose), robot_vel=rows(tr.vel),
        robot_radius=scene.robot_radius, people_pos=rows(tr.people_pos), people_vel=rows(tr.people_vel),
        people_mask=rows(tr.people_mask), people_radius=batch.people_radius, goal=batch.goal,
        goal_tolerance=scene.goal_tolerance, time_limit=batch.time_limit, social_work=rows(tr.social_work),
        wall_collision=rows(tr.collided_wall), reached=batch.success, collided=batch.collision,
        recovery=rows(tr.recovery_event == RECOVERY),
    ))
    m["time_to_goal"] = torch.where(batch.success, batch.time, torch.full_like(batch.time, float("nan")))
    return m


def json_safe(obj: Any) -> Any:
    """``obj`` with every non-finite float (an undefined metric: NaN) as ``None``, nested dicts and lists
    included, so summary files are strict JSON (``null``) that jq or a browser can read."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    return obj
