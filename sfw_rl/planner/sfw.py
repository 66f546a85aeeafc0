"""The Social Force Window (SFW) planner, batched: DWA trajectory scoring plus an SFM "social work" cost.

One call scores every candidate (v, w) of every row at once. Rows ``B``, candidates ``C``, people ``P``
and laser points ``R`` are tensor dimensions; the only Python loop runs over the ``T`` rollout steps
(10 by default), because each step depends on the previous one. The algorithm is the reference's
with its four known defects fixed; docs/planner.md gives the algorithm and lists every choice and every
departure from the reference and from nav2. The SFM comes from :mod:`sfw_rl.sim.sfm`, the same functions that move the
simulator's pedestrians, so prediction and simulation cannot drift apart.

The DWA baseline is this planner with the social weight ``w_s = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import torch
from torch import Tensor

from sfw_rl.compiling import compile_fn
from sfw_rl.sim.collision import person_contact
from sfw_rl.sim.maps import WorldTensors
from sfw_rl.sim.sfm import (
    SFMParams,
    goal_force_xy,
    mutual_social_force,
    obstacle_force_xy,
    pair_validity,
    robot_on_people_xy,
    upper_pairs,
    wrap_angle,
)

from .config import WEIGHT_NAMES, inscribed_radius, rollout_steps, validate_planner_config
from .costmap import LocalCostmap
from .perception import PlannerInput

# Where a command came from (PlannerOutput.source).
GRID, APPROACH, AT_GOAL, BLOCKED = 0, 1, 2, 3
# C_s is the social work integrated over the horizon in units of the reference's 0.25 s step: it equals
# the reference's plain sum at the default granularity and no longer scales with the number of steps.
WORK_REFERENCE_STEP = 0.25
_LARGE = 1 << 30


@dataclass
class PlannerOutput:
    """One planning cycle of ``B`` rows over ``C`` grid candidates and ``T`` rollout steps."""

    cmd: Tensor  # [B,2] (v, w) to execute
    costs: Tensor  # [B,5] C_d, C_h, C_v, C_o, C_s of the executed trajectory (0 when stopped)
    total: Tensor  # [B,C] weighted cost J of each grid candidate, inf where rejected
    valid: Tensor  # [B,C] bool
    chosen: Tensor  # [B] long grid index of the command, -1 when it did not come from the grid
    source: Tensor  # [B] long: GRID, APPROACH, AT_GOAL or BLOCKED
    terms: Tensor  # [B,C,5] the five cost terms of every grid candidate
    trajectories: Tensor | None = None  # [B,C,T,2] rollout positions (if asked for)


def candidate_grid(cfg, device: torch.device | str = "cpu", dtype: torch.dtype = torch.float32) -> Tensor:
    """The fixed candidate set [C,2]: n_v speeds in [0, v_max] x n_w turn rates, (0, 0) dropped.

    Order as the reference enumerates them: speed ascending, then turn rates 0, +s, -s, +2s, -2s, ...
    With the defaults (5 x 9) this is 44 candidates.
    """
    half = (cfg.n_w - 1) // 2
    ws = [0.0]
    for k in range(1, half + 1):
        ws += [cfg.w_max * k / half, -cfg.w_max * k / half]
    out = [(cfg.v_max * i / (cfg.n_v - 1), w) for i in range(cfg.n_v) for w in ws
           if not (i == 0 and w == 0.0)]
    return torch.tensor(out, device=device, dtype=dtype)


def tie_rank(cands: Tensor) -> Tensor:
    """Rank [C] of each candidate in the tie-break order: higher v first, then lower |w|, then index."""
    c = cands.shape[0]
    keys = sorted(range(c), key=lambda i: (-float(cands[i, 0]), abs(float(cands[i, 1])), i))
    rank = torch.empty(c, dtype=torch.long, device=cands.device)
    rank[torch.tensor(keys, device=cands.device)] = torch.arange(c, device=cands.device)
    return rank


def costmap_from_distance(distance: Tensor, inscribed: float, inflation: float, scaling: float) -> Tensor:
    """Nav2-style normalised cost (cost/255) of each cell from its obstacle distance; inf where lethal.

    Lethal within the inscribed radius (the footprint touches an obstacle), then
    252 * exp(-scaling * (d - inscribed)) out to the inflation radius, 0 beyond.
    """
    inflated = 252.0 * torch.exp(-scaling * (distance - inscribed)) / 255.0
    cost = torch.where(distance <= inflation, inflated, torch.zeros_like(distance))
    return torch.where(distance <= inscribed, torch.full_like(distance, math.inf), cost)


def planner_sfm(cfg, base: SFMParams | None = None) -> SFMParams:
    """The SFM constants the planner uses: ``base`` (lightsfm defaults) with the planner config's weights
    and obstacle mode applied (the reference read these parameters and never applied them)."""
    base = base or SFMParams()
    return replace(base, goal_weight=float(cfg.sfm_goal_weight),
                   obstacle_weight=float(cfg.sfm_obstacle_weight), social_weight=float(cfg.sfm_people_weight),
                   obstacle_mode=str(cfg.obstacle_mode))


def compact(mask: Tensor, *tensors: Tensor, minimum: int = 0) -> tuple[Tensor, ...]:
    """Move the valid entries of ``mask`` [B,N] to the front of dim 1 (stable) and cut N to the largest
    valid count, so padded people slots and laser misses cost nothing; then pad with invalid (zero) slots
    up to ``minimum`` (a compiled rollout specialises on sizes 0 and 1). Returns (mask, *tensors)."""
    n_max = mask.shape[1]
    n = int(mask.sum(-1).amax()) if mask.shape[0] and n_max else 0
    if n < n_max:
        order = torch.argsort((~mask).to(torch.uint8), dim=1, stable=True)[:, :n]

        def take(t: Tensor) -> Tensor:
            idx = order.view(*order.shape, *([1] * (t.ndim - 2))).expand(*order.shape, *t.shape[2:])
            return t.gather(1, idx)

        mask, tensors = take(mask), tuple(take(t) for t in tensors)
    if mask.shape[1] < minimum:
        extra = minimum - mask.shape[1]

        def pad(t: Tensor) -> Tensor:
            return torch.cat((t, t.new_zeros(t.shape[0], extra, *t.shape[2:])), 1)

        mask, tensors = pad(mask), tuple(pad(t) for t in tensors)
    return (mask, *tensors)


def check_weights(weights: Tensor, batch: int) -> None:
    """Weights must be [B,5], finite and >= 0; a bad row fails loudly instead of steering the robot."""
    if weights.ndim != 2 or weights.shape != (batch, len(WEIGHT_NAMES)):
        raise ValueError(f"planner weights: expected shape [{batch}, 5] {list(WEIGHT_NAMES)}, got "
                         f"{list(weights.shape)}")
    bad = ~torch.isfinite(weights) | (weights < 0)
    if bool(bad.any()):
        row, col = (int(i) for i in bad.nonzero()[0])
        raise ValueError(f"planner weights: row {row} {WEIGHT_NAMES[col]} must be finite and >= 0, "
                         f"got {float(weights[row, col])}")


class SFWPlanner:
    """Batched SFW planner over one world.

    ``plan(inp, weights)`` takes a :class:`PlannerInput` of ``B`` rows and weights [B,5] in the order
    [w_d, w_h, w_v, w_o, w_s] (each row its own weights, every call) and returns a :class:`PlannerOutput`.
    """

    def __init__(self, cfg, world: WorldTensors, sfm_params: SFMParams | None = None):
        validate_planner_config(cfg)
        self.cfg = cfg
        self.device = torch.device(cfg.device)
        self.dtype = getattr(torch, cfg.dtype)
        self.sfm = planner_sfm(cfg, sfm_params)
        # predicted people stop at their naive goal (reference: goal radius = person radius)
        self.people_sfm = replace(self.sfm, goal_radius=float(cfg.people_radius))
        self.steps = rollout_steps(cfg)
        self.dt = float(cfg.sim_time) / self.steps
        self.candidates = candidate_grid(cfg, self.device, self.dtype)  # [C,2]
        self.rank = tie_rank(self.candidates)
        self.world = world
        # the map's placement as 0-d float64 tensors, not floats: a compiled step bakes floats in
        # (sfw_rl.compiling), and these differ from world to world, so as tensors one graph serves every world
        # (the values and the arithmetic are those of floats: a 0-d tensor does not promote the float32 ones)
        def scalar(value: float) -> Tensor:
            return torch.tensor(float(value), dtype=torch.float64, device=self.device)

        self.resolution = scalar(world.resolution)
        self.origin = (scalar(world.origin[0]), scalar(world.origin[1]))
        self.bounds = tuple(scalar(b) for b in world.bounds)
        distance = world.distance.to(self.device, self.dtype)
        self.grid_shape = tuple(distance.shape)
        self.cost_grid = costmap_from_distance(distance, inscribed_radius(cfg), float(cfg.inflation_radius),
                                               float(cfg.cost_scaling)).reshape(-1)
        self.distance_grid = distance.reshape(-1)  # the map's wall clearance, for the collision test
        self.costmap_mode = str(cfg.costmap)
        self.local_costmap = LocalCostmap(float(cfg.costmap_size), float(cfg.costmap_resolution),
                                          float(cfg.inflation_radius), inscribed_radius(cfg),
                                          float(cfg.cost_scaling), float(cfg.obstacle_max_range),
                                          float(cfg.v_max) * float(cfg.sim_time), self.device, self.dtype,
                                          bool(cfg.compile))
        # the collision geometry (sfw_rl.sim.collision): the simulator's margins plus the safety margin
        self.person_reach = float(cfg.person_margin) + float(cfg.safety_margin)
        self.wall_reach = float(cfg.robot_radius) + float(cfg.wall_margin) + float(cfg.safety_margin)
        self._step = compile_fn(self._step_impl, dynamic=True) if cfg.compile else self._step_impl
        self._cheap = compile_fn(self._cheap_step_impl, dynamic=True) if cfg.compile else self._cheap_step_impl

    @property
    def num_candidates(self) -> int:
        return self.candidates.shape[0]

    def default_weights(self, batch: int) -> Tensor:
        """The config's weights repeated for ``batch`` rows, [B,5]."""
        w = torch.tensor(list(self.cfg.weights), device=self.device, dtype=self.dtype)
        return w.expand(batch, 5).clone()

    # ------------------------------------------------------------------ pieces

    def cell_cost(self, xy: Tensor) -> Tensor:
        """Normalised costmap cost at points [...,2] (nearest cell); inf when lethal or off the map."""
        return self.cell_cost_xy(xy[..., 0], xy[..., 1])

    def cell_cost_xy(self, x: Tensor, y: Tensor) -> Tensor:
        """:meth:`cell_cost` at points (x, y) [...]."""
        cost, _ = self._static_xy(x, y)
        return cost

    def _static_xy(self, x: Tensor, y: Tensor) -> tuple[Tensor, Tensor]:
        """Static costmap cost (inf when lethal or off the map) and map clearance (0 off the map) at (x, y)."""
        h, w = self.grid_shape
        col = torch.floor((x - self.origin[0]) / self.resolution).long()
        row = torch.floor((y - self.origin[1]) / self.resolution).long()
        x0, y0, x1, y1 = self.bounds
        inside = (row >= 0) & (row < h) & (col >= 0) & (col < w) & (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        idx = row.clamp(0, h - 1) * w + col.clamp(0, w - 1)
        cost = torch.where(inside, self.cost_grid[idx], torch.full_like(x, math.inf))
        clearance = torch.where(inside, self.distance_grid[idx], torch.zeros_like(x))
        return cost, clearance

    def people_step(self, px: Tensor, py: Tensor, vx: Tensor, vy: Tensor, gx: Tensor, gy: Tensor, mask: Tensor,
                    rfx: Tensor, rfy: Tensor, pairs: tuple[Tensor, Tensor, Tensor], moving: Tensor | None = None,
                    pair_valid: Tensor | None = None, people_first: bool = False
                    ) -> tuple[Tensor, Tensor, Tensor, Tensor]:
        """Advance predicted people (per axis, [...,P]) one rollout step under the SFM: naive goal (gx, gy),
        the other perceived people (each pair once) and the force (rfx, rfy) of the robot as an agent,
        all from the state at the start of the step. ``pairs``: :func:`upper_pairs` of P (an argument, so a
        compiled step does not specialise on the people count). Unperceived slots, and standing people
        (``moving`` False: static, or waiting out a start delay), keep zero velocity and stay in place.
        ``people_first``: the exact prediction's people [P, B, K] (:func:`mutual_social_force`'s
        ``agents_first``) instead of [..., P]."""
        p, v0 = self.people_sfm, float(self.cfg.people_velocity)
        fx, fy = goal_force_xy(px, py, vx, vy, gx, gy, v0, p)
        mx, my = mutual_social_force(px, py, vx, vy, mask, p, pairs, pair_valid, agents_first=people_first)
        vx = vx + (fx + mx + rfx) * self.dt
        vy = vy + (fy + my + rfy) * self.dt
        scale = (v0 / torch.sqrt(vx * vx + vy * vy).clamp(min=1e-12)).clamp(max=1.0)
        zero = torch.zeros_like(vx)
        free = mask if moving is None else mask & moving
        vx, vy = torch.where(free, vx * scale, zero), torch.where(free, vy * scale, zero)
        return px + vx * self.dt, py + vy * self.dt, vx, vy

    def _pairs(self, n: int) -> tuple[Tensor, Tensor, Tensor]:
        i, j, incidence = upper_pairs(n, self.device)
        return i, j, incidence.to(self.dtype)

    def robot_people_forces(self, x: Tensor, y: Tensor, rvx: Tensor, rvy: Tensor, px: Tensor, py: Tensor,
                            vx: Tensor, vy: Tensor, mask: Tensor, work_too: bool, people_first: bool = False
                            ) -> tuple[Tensor, Tensor, Tensor | None, Tensor | None]:
        """:func:`robot_on_people_xy` with the planner's SFM: the side-preferring force moves the
        predicted people (the robot feels its negation); with ``work_too`` also the social work's."""
        return robot_on_people_xy(x, y, rvx, rvy, px, py, vx, vy, mask, self.sfm,
                                  self.sfm.work_people_epsilon if work_too else None, people_first)

    def _step_impl(self, x: Tensor, y: Tensor, th: Tensor, v: Tensor, w: Tensor, vc: Tensor, wc: Tensor,
                   px: Tensor, py: Tensor, vx: Tensor, vy: Tensor, rfx: Tensor, rfy: Tensor, gx: Tensor,
                   gy: Tensor, mask: Tensor, moving: Tensor, radius: Tensor, ptx: Tensor, pty: Tensor,
                   pts_mask: Tensor, lcost: Tensor, lox: Tensor, loy: Tensor,
                   pairs: tuple[Tensor, Tensor, Tensor], pair_valid: Tensor, valid: Tensor, cost_sum: Tensor,
                   work_sum: Tensor, predict: bool, social: bool) -> tuple[Tensor, ...]:
        """One rollout step of every candidate [B,K]: move the people (``predict``: per candidate, under
        the robot's force ``rf`` from the start of the step), ramp the velocity toward the sample under
        the acceleration limits, integrate the unicycle, then score the new state. With ``predict`` the
        people (and ``rf``, ``gx``, ``gy``, ``mask``, ``moving``, ``radius``) are people-first [P,B,K] (or
        [P,B,1]); without, the shared [B,1,P].

        Returns the new robot state (x, y, th, v, w), people state (px, py, vx, vy), the robot's force on
        the people at the new state (the next step's ``rf``), and the rollout's sums so far with this step
        added, each [B,K]: ``valid`` (every step on the map, not lethal, no wall or person within the
        collision geometry's reach), ``cost_sum`` (the normalised costmap cost of the valid steps) and
        ``work_sum`` (social work). Summing inside the step keeps those [B,K] additions out of eager mode
        (a compiled step fuses them). The costmap is the static one, the laser one (``lcost`` from
        :class:`LocalCostmap`, region origin ``lox, loy``) or the larger of both (``planner.costmap``).
        """
        cfg, dt = self.cfg, self.dt
        rr = float(cfg.robot_radius)
        av, aw = float(cfg.max_trans_acc) * dt, float(cfg.max_rot_acc) * dt
        pd = 0 if predict else -1  # the people's dimension
        if predict:
            px, py, vx, vy = self.people_step(px, py, vx, vy, gx, gy, mask, rfx, rfy, pairs, moving, pair_valid,
                                              people_first=True)
        v = v + (vc - v).clamp(-av, av)
        w = w + (wc - w).clamp(-aw, aw)
        mid = th + 0.5 * w * dt  # midpoint unicycle, as the simulator integrates
        x = x + v * torch.cos(mid) * dt
        y = y + v * torch.sin(mid) * dt
        th = wrap_angle(th + w * dt)
        static_cost, clearance = self._static_xy(x, y)
        mode = self.costmap_mode
        if mode == "static":
            cost = static_cost
        else:
            laser_cost = self.local_costmap.lookup(lcost, lox, loy, x, y)
            cost = laser_cost if mode == "laser" else torch.maximum(laser_cost, static_cost)
        # off the map the clearance is 0, so the wall test also rejects leaving the map
        ok = torch.isfinite(cost) & (clearance >= self.wall_reach)
        hit = person_contact(x, y, px, py, rr, radius, self.person_reach, mask, predict)
        ok = ok & ~hit.any(pd)
        work = torch.zeros_like(x)
        if predict or social:
            rvx, rvy = v * torch.cos(th), v * torch.sin(th)
            rfx, rfy, wx, wy = self.robot_people_forces(x, y, rvx, rvy, px, py, vx, vy, mask, social, predict)
            if social:
                sx, sy = -rfx.sum(pd), -rfy.sum(pd)  # on the robot: the negation, summed over people
                ox, oy = obstacle_force_xy(x, y, rr, ptx, pty, pts_mask, self.sfm)
                work = (torch.sqrt(sx * sx + sy * sy) + torch.sqrt(ox * ox + oy * oy)
                        + torch.sqrt(wx * wx + wy * wy).sum(pd))
        cost_sum = cost_sum + torch.where(ok, cost, torch.zeros_like(cost))
        return x, y, th, v, w, px, py, vx, vy, rfx, rfy, valid & ok, cost_sum, work_sum + work

    def approach_command(self, inp: PlannerInput) -> Tensor:
        """The reference's approach trajectory [B,2] near the goal: speed falls from v_max to v_min with
        the goal distance, turn rate grows from min_rot_vel to w_max with the waypoint bearing."""
        cfg = self.cfg
        dist = torch.linalg.vector_norm(inp.goal - inp.pose[:, :2], dim=-1)
        d = inp.waypoint - inp.pose[:, :2]
        bearing = wrap_angle(torch.atan2(d[:, 1], d[:, 0]) - inp.pose[:, 2])
        frac = (dist / float(cfg.approach_distance)).clamp(max=1.0)
        v = float(cfg.v_min) + (float(cfg.v_max) - float(cfg.v_min)) * frac
        w = torch.sign(bearing) * (float(cfg.min_rot_vel)
                                   + (float(cfg.w_max) - float(cfg.min_rot_vel)) * bearing.abs() / math.pi)
        return torch.stack((v, w), -1)

    # ------------------------------------------------------------------ rollout

    def rollout(self, inp: PlannerInput, cands: Tensor, social: bool = True,
                trajectories: bool = False) -> dict[str, Tensor]:
        """Roll out candidates ``cands`` [B,K,2] from every row's state and score them.

        Returns ``terms`` [B,K,5] (C_d, C_h, C_v, C_o, C_s), ``valid`` [B,K] and, if asked, ``xy``
        [B,K,T,2] and the predicted people ``people`` [B,K,T,P,2] (P after compaction). ``social=False``
        skips the social work (C_s = 0), which changes no decision when every row's w_s is 0.
        """
        cfg = self.cfg
        b, k = cands.shape[:2]
        dev, dt_ = self.device, self.dtype
        exact = cfg.prediction == "exact"
        shape = (b, k)
        # contiguous copies: every step then sees the same layouts (one compiled graph, not two)
        x, y, th = (inp.pose[:, i:i + 1].expand(shape).contiguous() for i in range(3))
        v, w = (inp.vel[:, i:i + 1].expand(shape).contiguous() for i in range(2))
        vc, wc = cands[..., 0].contiguous(), cands[..., 1].contiguous()
        # people and laser points per axis, [B,1,P] / [B,1,R]: shared by the candidates until they diverge
        mask = inp.people_mask.unsqueeze(1)
        moving = ~inp.standing().unsqueeze(1)
        radius = inp.people_radius.unsqueeze(1)
        px, py = (inp.people_pos[..., i].unsqueeze(1) for i in range(2))
        vx, vy = (inp.people_vel[..., i].unsqueeze(1) for i in range(2))
        t_goal = float(cfg.naive_goal_time)
        gx, gy = px + t_goal * vx, py + t_goal * vy  # naive goals
        ptx, pty = (inp.laser_points[..., i].unsqueeze(1) for i in range(2))
        pts_mask = inp.laser_mask.unsqueeze(1)
        lcost, lox, loy = self.laser_costmap(inp)
        pairs = self._pairs(px.shape[-1])
        pair_valid = pair_validity(mask, pairs, dt_)  # once per plan, not per step and candidate
        # the robot's force on the people at the start (every candidate starts from the same state)
        x0, y0, th0, v0 = x[:, :1], y[:, :1], th[:, :1], v[:, :1]
        rfx, rfy, _, _ = self.robot_people_forces(x0, y0, v0 * torch.cos(th0), v0 * torch.sin(th0), px, py, vx, vy,
                                                  mask, False)
        if exact:
            # per-candidate people from the start, people-first [P,B,K]: one layout, so one compiled graph for
            # every step; each pair's operands are whole [B,K] slabs and the pairs add up in one wide matmul
            n = px.shape[-1]
            px, py, vx, vy, rfx, rfy = (t.permute(2, 0, 1).expand(n, b, k).contiguous()
                                        for t in (px, py, vx, vy, rfx, rfy))
            # contiguous: a permuted operand would lend its strides to the step's outputs, and the next step's
            # inputs would then need a graph of their own
            gx, gy, mask, moving, radius, pair_valid = (t.permute(2, 0, 1).contiguous()
                                                        for t in (gx, gy, mask, moving, radius, pair_valid))
        else:  # cheap: one prediction per row, the robot keeping its current velocity
            seq = self._cheap_prediction(inp, px, py, vx, vy, gx, gy, mask, moving, rfx, rfy, pairs, pair_valid)
            rf0 = rfx, rfy
        valid = torch.ones(shape, dtype=torch.bool, device=dev)
        cost_sum = torch.zeros(shape, device=dev, dtype=dt_)
        work_sum = torch.zeros(shape, device=dev, dtype=dt_)
        xy, people = [], []
        for step in range(self.steps):
            if not exact:  # the step's own robot force is unused; passing rf0 keeps one layout
                px, py, vx, vy = seq[step]
                rfx, rfy = rf0
            x, y, th, v, w, px, py, vx, vy, rfx, rfy, valid, cost_sum, work_sum = self._step(
                x, y, th, v, w, vc, wc, px, py, vx, vy, rfx, rfy, gx, gy, mask, moving, radius, ptx, pty,
                pts_mask, lcost, lox, loy, pairs, pair_valid, valid, cost_sum, work_sum, exact, social)
            if trajectories:
                xy.append(torch.stack((x, y), -1))
                qx, qy = (px.permute(1, 2, 0), py.permute(1, 2, 0)) if exact else (px, py)
                people.append(torch.stack((qx.expand(b, k, qx.shape[-1]), qy.expand(b, k, qy.shape[-1])), -1))
        d = inp.waypoint.unsqueeze(1) - torch.stack((x, y), -1)
        c_d = (d * d).sum(-1)
        c_h = wrap_angle(torch.atan2(d[..., 1], d[..., 0]) - th).abs() / math.pi
        c_v = (float(cfg.v_max) - v).abs() / float(cfg.v_max)
        c_o = cost_sum / self.steps
        c_s = work_sum * (self.dt / WORK_REFERENCE_STEP)
        out = {"terms": torch.stack((c_d, c_h, c_v, c_o, c_s), -1), "valid": valid}
        if trajectories:
            out["xy"] = torch.stack(xy, 2)
            out["people"] = torch.stack(people, 2)  # [B,K,T,P,2] predicted people at each step
        return out

    def _cheap_prediction(self, inp: PlannerInput, px: Tensor, py: Tensor, vx: Tensor, vy: Tensor, gx: Tensor,
                          gy: Tensor, mask: Tensor, moving: Tensor, rfx: Tensor, rfy: Tensor,
                          pairs: tuple[Tensor, Tensor, Tensor], pair_valid: Tensor) -> list[tuple[Tensor, ...]]:
        """People states (px, py, vx, vy) [B,1,P] after each step, predicted once per row against a robot
        that keeps its current (v, w): shared by all candidates, so the SFM runs per row, not per candidate.
        ``rf`` is the robot's force on the people at the start."""
        x, y, th = inp.pose[:, 0:1], inp.pose[:, 1:2], inp.pose[:, 2:3]
        v, w = inp.vel[:, 0:1], inp.vel[:, 1:2]
        seq = []
        for _ in range(self.steps):
            x, y, th, px, py, vx, vy, rfx, rfy = self._cheap(x, y, th, v, w, px, py, vx, vy, gx, gy, mask, moving,
                                                             rfx, rfy, pairs, pair_valid)
            seq.append((px, py, vx, vy))
        return seq

    def _cheap_step_impl(self, x: Tensor, y: Tensor, th: Tensor, v: Tensor, w: Tensor, px: Tensor, py: Tensor,
                         vx: Tensor, vy: Tensor, gx: Tensor, gy: Tensor, mask: Tensor, moving: Tensor, rfx: Tensor,
                         rfy: Tensor, pairs: tuple[Tensor, Tensor, Tensor], pair_valid: Tensor) -> tuple[Tensor, ...]:
        """One step of the cheap prediction: people under the robot's force, then the robot at constant
        (v, w), then the robot's force on the people at the new state."""
        px, py, vx, vy = self.people_step(px, py, vx, vy, gx, gy, mask, rfx, rfy, pairs, moving, pair_valid)
        mid = th + 0.5 * w * self.dt
        x, y = x + v * torch.cos(mid) * self.dt, y + v * torch.sin(mid) * self.dt
        th = wrap_angle(th + w * self.dt)
        rfx, rfy, _, _ = self.robot_people_forces(x, y, v * torch.cos(th), v * torch.sin(th), px, py, vx, vy, mask,
                                                  False)
        return x, y, th, px, py, vx, vy, rfx, rfy

    # ------------------------------------------------------------------ decision

    def _compacted(self, inp: PlannerInput) -> PlannerInput:
        """The same input with unperceived people and laser misses dropped where no row needs them (at
        least two slots of each when compiled, so one graph serves every count)."""
        minimum = 2 if self.cfg.compile else 0
        pm, ppos, pvel, prad, pstand = compact(inp.people_mask, inp.people_pos, inp.people_vel, inp.people_radius,
                                               inp.standing(), minimum=minimum)
        lm, pts = compact(inp.laser_mask, inp.laser_points, minimum=minimum)
        return replace(inp, people_mask=pm, people_pos=ppos, people_vel=pvel, people_radius=prad,
                       people_standing=pstand, laser_mask=lm, laser_points=pts)

    def laser_costmap(self, inp: PlannerInput) -> tuple[Tensor, Tensor, Tensor]:
        """The laser costmap of every row (:class:`LocalCostmap`): costs [B, side^2] and region origin
        [B,1] x2. Marked from ``inp.scan_points`` (every beam), or from the laser points when the input
        carries no scan; a one-cell dummy with ``planner.costmap: static``."""
        b = inp.batch_size
        if self.costmap_mode == "static":
            z = torch.zeros(b, 1, device=self.device, dtype=self.dtype)
            return z, z, z
        if inp.scan_points is not None:
            pts, m = inp.scan_points, inp.scan_mask
        else:
            pts, m = inp.laser_points, inp.laser_mask
        return self.local_costmap.build(inp.pose, pts, m)

    @torch.no_grad()
    def plan(self, inp: PlannerInput, weights: Tensor, trajectories: bool = False) -> PlannerOutput:
        """Choose a command for every row.

        Order of the rules: within ``xy_goal_tolerance`` of the goal stop; within ``approach_distance``
        use the approach trajectory if it is valid; else the lowest-cost valid grid candidate (ties:
        higher v, then lower |w|); when every candidate is rejected, stop.
        """
        inp = inp.to(self.device, self.dtype)
        weights = torch.as_tensor(weights).to(self.device, self.dtype)
        check_weights(weights, inp.batch_size)
        # one decision for the whole batch, so a row's C_s never depends on which group it lands in
        social = bool((weights[:, 4] > 0).any())
        groups = self.row_groups(inp)
        if len(groups) == 1:
            return self._plan_rows(inp, weights, trajectories, social)
        outs = [self._plan_rows(inp.index(rows), weights[rows], trajectories, social) for rows in groups]
        back = torch.argsort(torch.cat(groups))  # each row's place in the concatenated groups

        def merged(name: str) -> Tensor | None:
            parts = [getattr(o, name) for o in outs]
            return None if parts[0] is None else torch.cat(parts)[back]

        return PlannerOutput(**{f.name: merged(f.name) for f in fields(PlannerOutput)})

    def row_groups(self, inp: PlannerInput) -> list[Tensor]:
        """Row indices of the groups a batch is planned in: one group below ``2 * group_rows`` rows, else
        ``B // group_rows`` groups of consecutive rows in the order of (perceived people, laser points).

        Every row is padded to its batch's largest people and laser-point counts (:func:`compact`), so
        rows with few of either pay for the crowded ones; a group pads only to its own. The choices are
        the same: a row's rollout never reads another row (only the order of a sum over padding zeros
        may change, in the last bit)."""
        b, size = inp.batch_size, int(self.cfg.group_rows)
        if size == 0 or b < 2 * size:
            return [torch.arange(b, device=self.device)]
        key = inp.people_mask.sum(-1) * (inp.laser_mask.shape[1] + 1) + inp.laser_mask.sum(-1)
        order = torch.argsort(key, stable=True)
        n = b // size
        return list(order.tensor_split(n))

    def _plan_rows(self, inp: PlannerInput, weights: Tensor, trajectories: bool, social: bool) -> PlannerOutput:
        """:meth:`plan` for one group of rows: drop the padding no row of it needs, then decide."""
        inp = self._compacted(inp)
        if self.cfg.compile and inp.batch_size == 1:
            # a compiled step specialises on size-1 dims: plan the row twice rather than compile again; as a
            # real copy, since an expanded row's zero stride would fail the graph's stride guards all the same
            def twice(t: Tensor | None) -> Tensor | None:
                return None if t is None else t.expand(2, *t.shape[1:]).contiguous()

            two = PlannerInput(**{f.name: twice(getattr(inp, f.name)) for f in fields(PlannerInput)})
            out = self._decide(two, weights.expand(2, 5), trajectories, social)
            return PlannerOutput(**{f.name: None if getattr(out, f.name) is None else getattr(out, f.name)[:1]
                                    for f in fields(PlannerOutput)})
        return self._decide(inp, weights, trajectories, social)

    def _decide(self, inp: PlannerInput, weights: Tensor, trajectories: bool, social: bool) -> PlannerOutput:
        """:meth:`plan` on a compacted input with checked weights; ``social``: whether any row of the
        whole batch weighs the social work (else C_s is skipped, 0)."""
        cfg = self.cfg
        b = inp.batch_size
        grid = self.candidates.unsqueeze(0).expand(b, -1, -1)
        approach = self.approach_command(inp)
        dist = torch.linalg.vector_norm(inp.goal - inp.pose[:, :2], dim=-1)
        at_goal = dist < float(cfg.xy_goal_tolerance)
        near = ~at_goal & (dist < float(cfg.approach_distance))
        with_approach = bool(near.any())
        # the approach trajectory rides along as column C, when some row needs it
        cands = torch.cat((grid, approach.unsqueeze(1)), 1) if with_approach else grid
        roll = self.rollout(inp, cands, social, trajectories)
        c = self.num_candidates
        terms_all, valid_all = roll["terms"], roll["valid"]
        total_all = (terms_all * weights.unsqueeze(1)).sum(-1)
        total_all = torch.where(valid_all, total_all, torch.full_like(total_all, math.inf))
        terms, valid, total = terms_all[:, :c], valid_all[:, :c], total_all[:, :c]

        best = total.amin(-1, keepdim=True)
        tied = valid & (total <= best + float(cfg.tie_eps))
        ranked = torch.where(tied, self.rank.expand(b, c), torch.full((b, c), _LARGE, device=self.device))
        pick = ranked.argmin(-1)
        any_valid = valid.any(-1)

        use_approach = near & valid_all[:, c] if with_approach else near
        use_grid = ~at_goal & ~use_approach & any_valid
        source = torch.full((b,), BLOCKED, dtype=torch.long, device=self.device)
        source = torch.where(use_grid, torch.full_like(source, GRID), source)
        source = torch.where(use_approach, torch.full_like(source, APPROACH), source)
        source = torch.where(at_goal, torch.full_like(source, AT_GOAL), source)

        rows = torch.arange(b, device=self.device)
        zeros2 = torch.zeros(b, 2, device=self.device, dtype=self.dtype)
        cmd = torch.where(use_grid.unsqueeze(-1), self.candidates[pick], zeros2)
        cmd = torch.where(use_approach.unsqueeze(-1), approach, cmd)
        costs = torch.where(use_grid.unsqueeze(-1), terms[rows, pick], torch.zeros(b, 5, device=self.device,
                                                                                   dtype=self.dtype))
        if with_approach:
            costs = torch.where(use_approach.unsqueeze(-1), terms_all[:, c], costs)
        chosen = torch.where(use_grid, pick, torch.full_like(pick, -1))
        return PlannerOutput(cmd=cmd, costs=costs, total=total, valid=valid, chosen=chosen, source=source,
                             terms=terms, trajectories=roll["xy"][:, :c] if trajectories else None)
