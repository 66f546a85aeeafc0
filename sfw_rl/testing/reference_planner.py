"""Scalar reference of the SFW planner: plain Python loops over candidates, rollout steps, people and
laser points, with the ``math`` module. Used only by tests and the benchmark.

It is a direct reading of the algorithm in docs/planner.md (docs/model.md section 2, defects fixed), written
independently of :mod:`sfw_rl.planner.sfw`, including its own scalar SFM formulas (docs/model.md section 1),
so that agreement between the two checks the batched planner's tensor bookkeeping: broadcasting,
masking, the order of the rollout updates and the selection rules.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from sfw_rl.planner.config import inscribed_radius, rollout_steps
from sfw_rl.planner.sfw import APPROACH, AT_GOAL, BLOCKED, GRID, WORK_REFERENCE_STEP, planner_sfm
from sfw_rl.sim.sfm import SFMParams

_TINY = 1e-9


def wrap(a: float) -> float:
    """Wrap to [-pi, pi) like torch.remainder(a + pi, 2 pi) - pi."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def _norm(x: float, y: float) -> float:
    return math.sqrt(x * x + y * y + _TINY * _TINY)


def social_force(px: float, py: float, vx: float, vy: float, qx: float, qy: float, ux: float, uy: float,
                 p: SFMParams, eps: float) -> tuple[float, float]:
    """Moussaid social force on agent (p, v) from agent (q, u)."""
    dx, dy = qx - px, qy - py
    d = _norm(dx, dy)
    ex, ey = dx / d, dy / d
    Dx, Dy = p.lambda_ * (vx - ux) + ex, p.lambda_ * (vy - uy) + ey
    Dn = _norm(Dx, Dy)
    tx, ty = Dx / Dn, Dy / Dn
    B = p.gamma * Dn
    theta = wrap(math.atan2(ey, ex) - math.atan2(ty, tx))
    theta = wrap(theta + eps * B)
    fv = -math.exp(-d / B - (p.n_prime * B * theta) ** 2)
    sign = (theta > 0) - (theta < 0)
    ft = -sign * math.exp(-d / B - (p.n * B * theta) ** 2)
    return p.social_weight * (fv * tx + ft * -ty), p.social_weight * (fv * ty + ft * tx)


def obstacle_force(px: float, py: float, radius: float, points: list[tuple[float, float]], p: SFMParams
                   ) -> tuple[float, float]:
    """Repulsion from obstacle points (sum, mean or nearest, as ``p.obstacle_mode``)."""
    if not points:
        return 0.0, 0.0
    if p.obstacle_mode == "nearest":
        best = min(range(len(points)), key=lambda k: _norm(px - points[k][0], py - points[k][1]))
        points = [points[best]]
    fx = fy = 0.0
    for ox, oy in points:
        dx, dy = px - ox, py - oy
        dist = _norm(dx, dy)
        mag = p.obstacle_weight * math.exp(-(dist - radius) / p.obstacle_sigma)
        fx += mag / dist * dx
        fy += mag / dist * dy
    if p.obstacle_mode == "mean":
        fx, fy = fx / len(points), fy / len(points)
    return fx, fy


def goal_force(px: float, py: float, vx: float, vy: float, gx: float, gy: float, v0: float, p: SFMParams
               ) -> tuple[float, float]:
    dx, dy = gx - px, gy - py
    dist = _norm(dx, dy)
    if dist > p.goal_radius:
        return (p.goal_weight * (v0 * dx / dist - vx) / p.relaxation_time,
                p.goal_weight * (v0 * dy / dist - vy) / p.relaxation_time)
    return -vx / p.relaxation_time, -vy / p.relaxation_time


@dataclass
class ScalarState:
    """One row of planner input as Python numbers; ``people`` holds perceived people only."""

    pose: tuple[float, float, float]
    vel: tuple[float, float]
    waypoint: tuple[float, float]
    goal: tuple[float, float]
    people: list[tuple[float, float, float, float, float]]  # x, y, vx, vy, radius
    points: list[tuple[float, float]]  # laser points (valid hits only)


def scalar_states(inp) -> list[ScalarState]:
    """Rows of a :class:`~sfw_rl.planner.perception.PlannerInput` as :class:`ScalarState` (masks applied)."""
    out = []
    for b in range(inp.batch_size):
        people = [(*(float(x) for x in inp.people_pos[b, i]), *(float(x) for x in inp.people_vel[b, i]),
                   float(inp.people_radius[b, i]))
                  for i in range(inp.people_pos.shape[1]) if bool(inp.people_mask[b, i])]
        points = [(float(inp.laser_points[b, k, 0]), float(inp.laser_points[b, k, 1]))
                  for k in range(inp.laser_points.shape[1]) if bool(inp.laser_mask[b, k])]
        out.append(ScalarState(tuple(float(x) for x in inp.pose[b]), tuple(float(x) for x in inp.vel[b]),
                               tuple(float(x) for x in inp.waypoint[b]), tuple(float(x) for x in inp.goal[b]),
                               people, points))
    return out


class ScalarPlanner:
    """The SFW planner for one row at a time, in loops."""

    def __init__(self, cfg, world, sfm_params: SFMParams | None = None):
        self.cfg = cfg
        self.sfm = planner_sfm(cfg, sfm_params)
        self.people_sfm = replace(self.sfm, goal_radius=float(cfg.people_radius))
        self.steps = rollout_steps(cfg)
        self.dt = cfg.sim_time / self.steps
        self.distance = world.distance.double().cpu().tolist()
        self.res = float(world.resolution)
        self.origin = (float(world.origin[0]), float(world.origin[1]))
        self.bounds = tuple(float(b) for b in world.bounds)
        self.inscribed = inscribed_radius(cfg)
        half = (cfg.n_w - 1) // 2
        ws = [0.0]
        for k in range(1, half + 1):
            ws += [cfg.w_max * k / half, -cfg.w_max * k / half]
        self.candidates = [(cfg.v_max * i / (cfg.n_v - 1), w) for i in range(cfg.n_v) for w in ws
                           if not (i == 0 and w == 0.0)]

    def cost(self, x: float, y: float) -> float:
        """Normalised Nav2 cost of the cell under (x, y); inf if lethal or off the map."""
        x0, y0, x1, y1 = self.bounds
        col = math.floor((x - self.origin[0]) / self.res)
        row = math.floor((y - self.origin[1]) / self.res)
        if not (0 <= row < len(self.distance) and 0 <= col < len(self.distance[0]) and x0 <= x <= x1
                and y0 <= y <= y1):
            return math.inf
        d = self.distance[row][col]
        if d <= self.inscribed:
            return math.inf
        if d <= self.cfg.inflation_radius:
            return 252.0 * math.exp(-self.cfg.cost_scaling * (d - self.inscribed)) / 255.0
        return 0.0

    def move_people(self, people: list[list[float]], goals: list[tuple[float, float]], rx: float, ry: float,
                    rvx: float, rvy: float) -> list[list[float]]:
        """One SFM step of every person: naive goal, the others, the robot as an agent."""
        p, dt, v0 = self.people_sfm, self.dt, self.cfg.people_velocity
        new = []
        for i, (px, py, vx, vy) in enumerate(people):
            fx, fy = goal_force(px, py, vx, vy, goals[i][0], goals[i][1], v0, p)
            for j, (qx, qy, ux, uy) in enumerate(people):
                if j != i:
                    sx, sy = social_force(px, py, vx, vy, qx, qy, ux, uy, p, p.epsilon)
                    fx, fy = fx + sx, fy + sy
            sx, sy = social_force(px, py, vx, vy, rx, ry, rvx, rvy, p, p.epsilon)
            fx, fy = fx + sx, fy + sy
            nvx, nvy = vx + fx * dt, vy + fy * dt
            speed = math.hypot(nvx, nvy)
            if speed > v0:
                nvx, nvy = nvx * v0 / speed, nvy * v0 / speed
            new.append([px + nvx * dt, py + nvy * dt, nvx, nvy])
        return new

    def social_work(self, rx: float, ry: float, rvx: float, rvy: float, people: list[list[float]],
                    points: list[tuple[float, float]]) -> float:
        p = self.sfm
        fx = fy = 0.0
        work_people = 0.0
        for qx, qy, ux, uy in people:
            sx, sy = social_force(rx, ry, rvx, rvy, qx, qy, ux, uy, p, p.epsilon)
            fx, fy = fx + sx, fy + sy
            gx, gy = social_force(qx, qy, ux, uy, rx, ry, rvx, rvy, p, p.work_people_epsilon)
            work_people += math.hypot(gx, gy)
        ox, oy = obstacle_force(rx, ry, self.cfg.robot_radius, points, p)
        return math.hypot(fx, fy) + math.hypot(ox, oy) + work_people

    def rollout(self, s: ScalarState, vc: float, wc: float, social: bool = True
                ) -> tuple[bool, tuple[float, float, float, float, float]]:
        """(valid, (C_d, C_h, C_v, C_o, C_s)) of one candidate; stops at the first rejection."""
        cfg, dt = self.cfg, self.dt
        x, y, th = s.pose
        v, w = s.vel
        people = [[px, py, vx, vy] for px, py, vx, vy, _ in s.people]
        radii = [r for *_, r in s.people]
        goals = [(px + cfg.naive_goal_time * vx, py + cfg.naive_goal_time * vy)
                 for px, py, vx, vy, _ in s.people]
        cheap = None
        if cfg.prediction == "cheap":
            cheap = []
            cx, cy, cth = x, y, th
            cp = people
            for _ in range(self.steps):
                cp = self.move_people(cp, goals, cx, cy, v * math.cos(cth), v * math.sin(cth))
                mid = cth + 0.5 * w * dt
                cx, cy = cx + v * math.cos(mid) * dt, cy + v * math.sin(mid) * dt
                cth = wrap(cth + w * dt)
                cheap.append(cp)
        cost_sum = work_sum = 0.0
        for k in range(self.steps):
            if cheap is None:
                people = self.move_people(people, goals, x, y, v * math.cos(th), v * math.sin(th))
            else:
                people = cheap[k]
            v += max(-cfg.max_trans_acc * dt, min(cfg.max_trans_acc * dt, vc - v))
            w += max(-cfg.max_rot_acc * dt, min(cfg.max_rot_acc * dt, wc - w))
            mid = th + 0.5 * w * dt
            x += v * math.cos(mid) * dt
            y += v * math.sin(mid) * dt
            th = wrap(th + w * dt)
            c = self.cost(x, y)
            if math.isinf(c):
                return False, (math.nan,) * 5
            cost_sum += c
            for (px, py, _, _), r in zip(people, radii, strict=True):
                if math.hypot(x - px, y - py) - (cfg.robot_radius + r) <= 0:
                    return False, (math.nan,) * 5
            if social:
                work_sum += self.social_work(x, y, v * math.cos(th), v * math.sin(th), people, s.points)
        dx, dy = s.waypoint[0] - x, s.waypoint[1] - y
        c_d = dx * dx + dy * dy
        c_h = abs(wrap(math.atan2(dy, dx) - th)) / math.pi
        c_v = abs(cfg.v_max - v) / cfg.v_max
        return True, (c_d, c_h, c_v, cost_sum / self.steps, work_sum * dt / WORK_REFERENCE_STEP)

    def plan(self, s: ScalarState, weights: list[float]) -> dict:
        """Decision for one row: ``cmd``, ``costs``, ``chosen`` (grid index or -1), ``source``, and the
        per-candidate ``valid``/``total``/``terms`` lists."""
        cfg = self.cfg
        social = weights[4] > 0
        totals, valids, terms = [], [], []
        for vc, wc in self.candidates:
            ok, t = self.rollout(s, vc, wc, social)
            valids.append(ok)
            terms.append(t)
            totals.append(sum(wi * ti for wi, ti in zip(weights, t, strict=True)) if ok else math.inf)
        best = min(totals)
        pick = -1
        for i, (vc, wc) in enumerate(self.candidates):
            if valids[i] and totals[i] <= best + cfg.tie_eps:
                if pick < 0 or (-vc, abs(wc)) < (-self.candidates[pick][0], abs(self.candidates[pick][1])):
                    pick = i
        dist = math.hypot(s.goal[0] - s.pose[0], s.goal[1] - s.pose[1])
        out = {"valid": valids, "total": totals, "terms": terms}
        if dist < cfg.xy_goal_tolerance:
            return {**out, "cmd": (0.0, 0.0), "costs": (0.0,) * 5, "chosen": -1, "source": AT_GOAL}
        if dist < cfg.approach_distance:
            bearing = wrap(math.atan2(s.waypoint[1] - s.pose[1], s.waypoint[0] - s.pose[0]) - s.pose[2])
            va = cfg.v_min + (cfg.v_max - cfg.v_min) * min(dist / cfg.approach_distance, 1.0)
            sign = (bearing > 0) - (bearing < 0)
            wa = sign * (cfg.min_rot_vel + (cfg.w_max - cfg.min_rot_vel) * abs(bearing) / math.pi)
            ok, t = self.rollout(s, va, wa, social)
            if ok:
                return {**out, "cmd": (va, wa), "costs": t, "chosen": -1, "source": APPROACH}
        if pick < 0:
            return {**out, "cmd": (0.0, 0.0), "costs": (0.0,) * 5, "chosen": -1, "source": BLOCKED}
        return {**out, "cmd": self.candidates[pick], "costs": terms[pick], "chosen": pick, "source": GRID}
