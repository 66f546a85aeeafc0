"""nav2's progress checker and recovery around the controller, batched over rows.

The paper's stack (nav2, its ``navigate_to_pose`` behaviour tree; docs/planner.md) fails the controller
when the robot has not moved ``progress_distance`` (0.5 m) within ``progress_time`` (10 s)
(``SimpleProgressChecker``), then runs a recovery: cancel control (the robot stops), wait
``recovery_wait`` (5 s), clear the costmaps, and retry, which re-runs the global planner; after
``max_recoveries`` (6) failed retries the navigation fails. :class:`Recovery` keeps that state machine
for every row as tensors; the caller stops the rows it reports as holding, and re-plans the global path
of the rows it reports as retrying (``Simulator.replan``).

With ``give_way`` (off by default: the paper's tree only waits) a recovery first pulls the robot over to
its right, :meth:`Recovery.give_way` steering it (turn, drive until the scan shows ``give_way_clearance``
to the right or ahead, turn back), and only then starts the wait: a person met head-on in a passage too
narrow to pass a centred robot can then squeeze by (docs/planner.md, "Head-on in a narrow passage").

Our local costmap is rebuilt from every scan, so "clear the costmaps" has nothing to forget; what a
retry changes is the global path, planned again with the obstacles the laser sees at that moment
(docs/planner.md, "Progress checker and recovery", says why).
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from sfw_rl.sim.geometry import wrap_angle
from sfw_rl.sim.lidar import beam_angles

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
        # give way: manoeuvre phase (0 none, 1 begun, 2 turn right, 3 drive, 4 turn back), heading and place
        # at its start
        self.give_way_on = self.enabled and bool(cfg.give_way)
        if self.give_way_on:
            self.turn = float(cfg.give_way_turn)
            self.speed = float(cfg.give_way_speed)
            self.clearance = float(cfg.give_way_clearance)
            self.max_drive = float(cfg.give_way_distance)
            self.turn_rate = float(cfg.give_way_turn_rate)
            self.radius = float(cfg.robot_radius)
        self.phase = torch.zeros(batch, dtype=torch.long, **f)
        self.yaw0 = torch.zeros(batch, **f)
        self.drive_from = torch.zeros(batch, 2, **f)
        self.began = torch.zeros(batch, **f)  # when the manoeuvre began (it is cut off after max_manoeuvre s)
        if self.give_way_on:  # both turns and the drive at their rates, plus 2 s for the base's accelerations
            self.max_manoeuvre = 2 * self.turn / self.turn_rate + self.max_drive / self.speed + 2.0

    def reset(self, mask: Tensor, xy: Tensor, t: Tensor) -> None:
        """Start over the rows of ``mask`` [B] (a new episode) at positions ``xy`` [B,2], times ``t`` [B]."""
        m = mask.to(self.anchor.device)
        self.anchor = torch.where(m.unsqueeze(-1), xy.to(self.anchor.dtype), self.anchor)
        self.anchor_t = torch.where(m, t.to(self.anchor_t.dtype), self.anchor_t)
        self.until = torch.where(m, torch.full_like(self.until, -1.0), self.until)
        self.count = torch.where(m, torch.zeros_like(self.count), self.count)
        self.failed = self.failed & ~m
        self.phase = torch.where(m, torch.zeros_like(self.phase), self.phase)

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
        if self.give_way_on:  # the wait starts when the give-way manoeuvre ends (give_way)
            self.until = torch.where(start, torch.full_like(self.until, math.inf), self.until)
            self.phase = torch.where(start, torch.ones_like(self.phase), self.phase)
        else:
            self.until = torch.where(start, t + self.wait, self.until)
        self.failed = self.failed | give_up
        event = torch.where(start, torch.full_like(event, RECOVERY), event)
        event = torch.where(done_waiting, torch.full_like(event, RETRY), event)
        event = torch.where(give_up, torch.full_like(event, FAILED), event)
        hold = active & (self.waiting | self.failed)
        return hold, event

    def command(self, cmd: Tensor, hold: Tensor, pose: Tensor, ranges: Tensor, t: Tensor) -> Tensor:
        """The command [B,2] each row follows this cycle: the controller's ``cmd``, zero while :meth:`update`
        holds the row, the give-way manoeuvre's while :meth:`give_way` steers it."""
        cmd = torch.where(hold.unsqueeze(-1), torch.zeros_like(cmd), cmd)
        if not self.give_way_on:
            return cmd
        steer, manoeuvre = self.give_way(pose, ranges, t)
        return torch.where(steer.unsqueeze(-1), manoeuvre.to(cmd.device, cmd.dtype), cmd)

    def give_way(self, pose: Tensor, ranges: Tensor, t: Tensor) -> tuple[Tensor, Tensor]:
        """The give-way manoeuvre of the rows in one (call after :meth:`update`, every planner cycle):
        ``steer`` [B] bool and ``cmd`` [B,2] (v, w) that replaces the held zero command of those rows.

        Turn right by ``give_way_turn`` (relative to the heading when the recovery began), drive straight
        until the scan shows ``give_way_clearance`` between the robot's disc and anything to its right or
        ahead (beams -150 .. +90 deg), or ``give_way_distance`` driven, then turn back to that
        heading; the recovery's wait starts there. Turning in place is safe for a disc robot; the drive
        stops on the scan before it can touch what the scan sees. A manoeuvre still unfinished after both
        turns and the drive at their rates plus 2 s ends there (the wait begins)."""
        steer = torch.zeros_like(self.failed)
        cmd = torch.zeros(self.failed.shape[0], 2, device=self.anchor.device)
        if not self.give_way_on or not bool((self.phase > 0).any()):
            return steer, cmd
        pose = pose.to(self.anchor.dtype)
        t = t.to(self.anchor_t.dtype)
        angles = beam_angles(ranges.shape[-1], ranges.device, ranges.dtype)
        swept = (angles > math.radians(-150)) & (angles < math.radians(90))  # its right side and all ahead
        gap = ranges.masked_fill(~swept, math.inf).amin(-1).to(pose.dtype) - self.radius
        yaw = pose[:, 2]
        begun = self.phase == 1
        self.yaw0 = torch.where(begun, yaw, self.yaw0)
        self.began = torch.where(begun, t, self.began)
        turning, driving, back = begun | (self.phase == 2), self.phase == 3, self.phase == 4
        turned = turning & (wrap_angle(yaw - (self.yaw0 - self.turn)) <= 0)
        self.drive_from = torch.where(turned.unsqueeze(-1), pose[:, :2], self.drive_from)
        driven = torch.linalg.vector_norm(pose[:, :2] - self.drive_from, dim=-1)
        close = gap <= self.clearance
        arrived = driving & (close | (driven >= self.max_drive))
        straight = back & (wrap_angle(yaw - self.yaw0) >= -0.05)
        straight = straight | ((self.phase > 0) & (t - self.began >= self.max_manoeuvre))  # never stuck in it
        phase = torch.where(begun, torch.full_like(self.phase, 2), self.phase)
        phase = torch.where(turned, torch.full_like(phase, 3), phase)
        phase = torch.where(arrived, torch.full_like(phase, 4), phase)
        phase = torch.where(straight, torch.zeros_like(phase), phase)
        self.until = torch.where(straight, t + self.wait, self.until)
        self.phase = phase
        steer = phase > 0
        v = torch.where(phase == 3, torch.full_like(yaw, self.speed), torch.zeros_like(yaw))
        w = torch.where(phase == 2, torch.full_like(yaw, -self.turn_rate),
                        torch.where(phase == 4, torch.full_like(yaw, self.turn_rate), torch.zeros_like(yaw)))
        return steer, torch.stack((v, w), -1)
