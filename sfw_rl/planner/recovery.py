"""nav2's progress checker and recovery around the controller, batched over rows.

The paper's stack (nav2, its ``navigate_to_pose`` behaviour tree; docs/planner.md) fails the controller
when the robot has not moved ``progress_distance`` (0.5 m) within ``progress_time`` (10 s)
(``SimpleProgressChecker``), then runs a recovery: cancel control (the robot stops), wait
``recovery_wait`` (5 s), clear the costmaps, and retry, which re-runs the global planner; after
``max_recoveries`` (6) failed retries the navigation fails. :class:`Recovery` keeps that state machine
for every row as tensors; the caller stops the rows it reports as holding, and re-plans the global path
of the rows it reports as retrying (``Simulator.replan``).

Our local costmap is rebuilt from every scan, so "clear the costmaps" has nothing to forget; what a
retry changes is the global path, planned again with the obstacles the laser sees at that moment
(docs/planner.md, "Progress checker and recovery", says why).
"""

from __future__ import annotations

import torch
from torch import Tensor

NONE, RECOVERY, RETRY, FAILED = 0, 1, 2, 3  # event codes of :meth:`Recovery.update`
EVENT_NAMES = {RECOVERY: "recovery", RETRY: "retry", FAILED: "navigation failed"}


class Recovery:
    """Progress checker + recovery state of ``batch`` rows (all tensors [B])."""

    def __init__(self, cfg, batch: int, device: torch.device | str):
        self.enabled = bool(cfg.recovery)
        self.distance = float(cfg.progress_distance)
        self.time = float(cfg.progress_time)
        self.wait = float(cfg.recovery_wait)
        self.max = int(cfg.max_recoveries)
        f = dict(device=device)
        self.anchor = torch.zeros(batch, 2, **f)  # where the progress checker last saw progress
        self.anchor_t = torch.zeros(batch, **f)
        self.until = torch.full((batch,), -1.0, **f)  # waiting until this time (< 0: not waiting)
        self.count = torch.zeros(batch, dtype=torch.long, **f)  # recoveries so far
        self.failed = torch.zeros(batch, dtype=torch.bool, **f)  # navigation failed: stopped for good

    def reset(self, mask: Tensor, xy: Tensor, t: Tensor) -> None:
        """Start over the rows of ``mask`` [B] (a new episode) at positions ``xy`` [B,2], times ``t`` [B]."""
        m = mask.to(self.anchor.device)
        self.anchor = torch.where(m.unsqueeze(-1), xy.to(self.anchor.dtype), self.anchor)
        self.anchor_t = torch.where(m, t.to(self.anchor_t.dtype), self.anchor_t)
        self.until = torch.where(m, torch.full_like(self.until, -1.0), self.until)
        self.count = torch.where(m, torch.zeros_like(self.count), self.count)
        self.failed = self.failed & ~m

    @property
    def waiting(self) -> Tensor:
        return self.until >= 0

    def update(self, xy: Tensor, t: Tensor, active: Tensor) -> tuple[Tensor, Tensor]:
        """One planner cycle at positions ``xy`` [B,2] and times ``t`` [B] for the rows still running
        (``active`` [B]). Returns ``hold`` [B] bool (the rows that must stop this cycle instead of
        following the controller) and ``event`` [B] long (NONE, RECOVERY: the progress check failed and
        a recovery began; RETRY: the wait is over, re-plan and go on; FAILED: the last recovery failed)."""
        event = torch.zeros_like(self.count)
        if not self.enabled:
            return torch.zeros_like(self.failed), event
        xy = xy.to(self.anchor.dtype)
        t = t.to(self.anchor_t.dtype)
        waiting = self.waiting & active
        done_waiting = waiting & (t >= self.until - 1e-6)
        # retry: back to the controller with a fresh progress window
        self.until = torch.where(done_waiting, torch.full_like(self.until, -1.0), self.until)
        fresh = done_waiting
        moving = active & ~self.waiting & ~self.failed & ~done_waiting
        moved = torch.linalg.vector_norm(xy - self.anchor, dim=-1) >= self.distance
        fresh = fresh | (moving & moved)
        self.anchor = torch.where(fresh.unsqueeze(-1), xy, self.anchor)
        self.anchor_t = torch.where(fresh, t, self.anchor_t)
        stuck = moving & ~moved & (t - self.anchor_t >= self.time - 1e-6)
        give_up = stuck & (self.count >= self.max)
        start = stuck & ~give_up
        self.count = self.count + start.long()
        self.until = torch.where(start, t + self.wait, self.until)
        self.failed = self.failed | give_up
        event = torch.where(start, torch.full_like(event, RECOVERY), event)
        event = torch.where(done_waiting, torch.full_like(event, RETRY), event)
        event = torch.where(give_up, torch.full_like(event, FAILED), event)
        hold = active & (self.waiting | self.failed)
        return hold, event
