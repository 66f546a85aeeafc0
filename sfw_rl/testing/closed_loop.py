"""Drive the simulator with the planner in closed loop until every row's episode ends.

A test harness for the planner on its own, without the RL environment (the evaluation app runs every
method, the static baselines included, through ``sfw_rl.envs.rollout.run_episodes``): perceive, plan, hold the
command for ``round(1 / (rate_hz * dt))`` simulator steps, repeat. Weights are a fixed [B,5] tensor or a
callable of the simulator state (an agent, a schedule). Per-row outcomes come back as tensors; with
``record=True`` every simulator step is stacked as ``[N, B, ...]`` for metrics, plots and logs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor

from sfw_rl.planner.perception import perceive
from sfw_rl.planner.recovery import RECOVERY, RETRY, Recovery
from sfw_rl.planner.sfw import SFWPlanner


@dataclass
class DriveResult:
    """Per-row outcome of :func:`drive`; tensors [B] unless noted."""

    success: Tensor  # bool: goal reached without a collision before the time limit
    reached: Tensor  # bool
    collided_wall: Tensor  # bool
    collided_person: Tensor  # bool
    timed_out: Tensor  # bool (the scenario's limit or ``max_time``)
    time: Tensor  # s, episode duration (until done or the loop stopped)
    path_length: Tensor  # m, sum of |dx| while active
    mean_speed: Tensor  # m/s, mean linear velocity over active steps
    min_person_gap: Tensor  # m, smallest robot-person distance minus both radii (inf: nobody there)
    recoveries: Tensor | None = None  # long, nav2-style recoveries (progress check failed) per row
    record: dict[str, Tensor] | None = None  # per simulator step, [N, B, ...]


def control_hold(rate_hz: float, dt: float) -> int:
    """Simulator steps per planner cycle; the planner period must be a whole number of steps."""
    hold = round(1.0 / (rate_hz * dt))
    if hold < 1 or abs(hold * rate_hz * dt - 1.0) > 1e-6:
        raise ValueError(f"planner.rate_hz: period 1/{rate_hz} s is not a multiple of sim.dt={dt} s")
    return hold


@torch.no_grad()
def drive(sim, planner: SFWPlanner, weights: Tensor | Callable[[object], Tensor],
          max_time: float | None = None, record: bool = False) -> DriveResult:
    """Run ``planner`` on ``sim`` (from its current state; reset it first) until every row is done.

    ``weights``: [B,5] (or [5], shared) or ``callable(sim.state) -> [B,5]``, called every planner cycle.
    ``max_time``: stop rows still running after this many seconds of simulated time (they count as
    timed out); by default the scenarios' own time limits end the episodes.
    """
    cfg = planner.cfg
    dt = sim.cfg.dt
    steps_per_plan = control_hold(cfg.rate_hz, dt)
    st = sim.state
    b = st.pose.shape[0]
    dev = st.pose.device
    start_t = st.t.clone()
    path = torch.zeros(b, device=dev)
    speed_sum = torch.zeros(b, device=dev)
    active_steps = torch.zeros(b, device=dev)
    min_gap = torch.full((b,), float("inf"), device=dev)
    stopped = torch.zeros(b, dtype=torch.bool, device=dev)  # by max_time
    rec: dict[str, list[Tensor]] = {k: [] for k in ("t", "pose", "vel", "cmd", "people_pos", "people_vel",
                                                    "people_mask", "weights", "costs", "source", "active",
                                                    "recovery_event")}
    recovery = Recovery(cfg, b, dev)
    recovery.reset(torch.ones(b, dtype=torch.bool, device=dev), st.pose[:, :2], st.t)
    recoveries = torch.zeros(b, dtype=torch.long, device=dev)
    n_steps = 0
    while True:
        active = ~st.done & ~stopped
        if not bool(active.any()):
            break
        ranges = sim.scan()
        hold, event = recovery.update(st.pose[:, :2], st.t, active)
        recoveries = recoveries + (event == RECOVERY).long()
        if bool((event == RETRY).any()):
            pts, hit = sim.laser_points(ranges)
            near = torch.linalg.vector_norm(pts - st.pose[:, None, :2], dim=-1) <= float(cfg.obstacle_max_range)
            sim.replan(event == RETRY, pts, hit & near)
        w = weights(st) if callable(weights) else weights
        w = torch.as_tensor(w, device=planner.device, dtype=planner.dtype)
        if w.ndim == 1:
            w = w.expand(b, -1)
        out = planner.plan(perceive(sim, ranges, cfg), w)
        cmd = recovery.command(out.cmd.to(dev, torch.float32), hold, st.pose, ranges, st.t)
        for k in range(steps_per_plan):
            active = ~st.done & ~stopped
            if record:
                for key, val in (("t", st.t), ("pose", st.pose), ("vel", st.vel), ("cmd", cmd),
                                 ("people_pos", st.ped_pos), ("people_vel", st.ped_vel),
                                 ("people_mask", st.ped_mask), ("weights", w), ("costs", out.costs),
                                 ("source", out.source), ("active", active),
                                 ("recovery_event", event if k == 0 else torch.zeros_like(event))):
                    rec[key].append(val.clone())
            before = st.pose[:, :2].clone()
            st = sim.step(cmd)
            n_steps += 1
            moved = torch.linalg.vector_norm(st.pose[:, :2] - before, dim=-1)
            path = path + torch.where(active, moved, torch.zeros_like(moved))
            speed_sum = speed_sum + torch.where(active, st.vel[:, 0], torch.zeros_like(moved))
            active_steps = active_steps + active.float()
            gaps = sim.person_gaps(st)
            gap = gaps.amin(-1) if gaps.shape[1] else torch.full((b,), float("inf"), device=dev)
            min_gap = torch.where(active, torch.minimum(min_gap, gap), min_gap)
        if max_time is not None:
            stopped = stopped | ((st.t - start_t) >= max_time - 1e-6)
    timed_out = st.timed_out | (stopped & ~st.done)
    result = DriveResult(
        success=st.reached & ~st.collided, reached=st.reached.clone(), collided_wall=st.collided_wall.clone(),
        collided_person=st.collided_person.clone(), timed_out=timed_out, time=st.t - start_t,
        path_length=path, mean_speed=speed_sum / active_steps.clamp(min=1), min_person_gap=min_gap,
        recoveries=recoveries,
    )
    if record and n_steps:
        result.record = {k: torch.stack(v) for k, v in rec.items()}
    return result
