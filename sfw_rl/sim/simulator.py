"""The batched social-navigation simulator: one robot and padded pedestrians per row, ``B`` rows.

Every state tensor has a leading batch dimension and a step is one tensor program: no Python loop over
rows, people, rays or segments. Rows can run different scenarios of one world, and any subset of rows can
be reset by a boolean mask (the rest are untouched), as TorchRL's partial ``_reset`` needs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np
import torch
from torch import Tensor

from . import lidar
from .collision import person_contact, wall_contact
from .config import SimConfig
from .geometry import crosses_segments, nearest_on_circles
from .maps import WorldTensors, build_world_tensors, nearest_wall_points, obstacle_distance
from .path import GridPlanner, PathError, lookahead, pad_paths
from .scenarios import ScenarioBank
from .sfm import (
    SFMParams,
    goal_force,
    mutual_social_force,
    obstacle_force,
    robot_interaction,
    robot_on_people_xy,
    upper_pairs,
    wrap_angle,
)
from .world import Scenario, World


@dataclass
class SimState:
    """Batched state; all tensors ``[B, ...]``."""

    scenario: Tensor  # [B] long, index into the bank
    t: Tensor  # [B] sim time, s
    steps: Tensor  # [B] long
    pose: Tensor  # [B,3] x, y, yaw
    vel: Tensor  # [B,2] v, w
    goal: Tensor  # [B,2]
    time_limit: Tensor  # [B]
    ped_mask: Tensor  # [B,P] bool
    ped_pos: Tensor  # [B,P,2]
    ped_vel: Tensor  # [B,P,2]
    ped_waypoints: Tensor  # [B,P,W,2]
    ped_n_waypoints: Tensor  # [B,P]
    ped_wp_idx: Tensor  # [B,P]
    ped_cyclic: Tensor  # [B,P]
    ped_speed: Tensor  # [B,P]
    ped_radius: Tensor  # [B,P]
    ped_static: Tensor  # [B,P]
    ped_delay: Tensor  # [B,P]
    path: Tensor  # [B,N,2] global path, padded with its last pose
    path_len: Tensor  # [B]
    path_progress: Tensor  # [B]
    collided_wall: Tensor  # [B] bool, set by the last step
    collided_person: Tensor  # [B] bool
    reached: Tensor  # [B] bool
    timed_out: Tensor  # [B] bool

    def clone(self) -> SimState:
        return SimState(**{f.name: getattr(self, f.name).clone() for f in fields(self)})

    @property
    def collided(self) -> Tensor:
        return self.collided_wall | self.collided_person

    @property
    def done(self) -> Tensor:
        return self.collided | self.reached | self.timed_out


class Simulator:
    """Steps robot and pedestrians of ``batch_size`` rows of one world."""

    def __init__(self, world: World, cfg: SimConfig | None = None, batch_size: int = 1,
                 scenarios: Sequence[str | Scenario] | None = None, device: str | torch.device | None = None):
        self.cfg = cfg or SimConfig()
        self.cfg.validate()
        self.device = torch.device(device or self.cfg.device)
        self.world = world
        self.batch_size = batch_size
        self.wt: WorldTensors = build_world_tensors(world, self.device, self.cfg.map_resolution)
        chosen = list(world.scenarios.values()) if scenarios is None else [
            world.scenario(s) if isinstance(s, str) else s for s in scenarios
        ]
        self.bank = ScenarioBank.from_scenarios(chosen, self.device, self.cfg.people.max_people)
        self.planner = GridPlanner(self.wt, self.cfg.robot.radius, self.cfg.path.resolution,
                                   self.cfg.path.clearance_weight, self.cfg.path.clearance_scale)
        self.sfm = SFMParams(social_weight=self.cfg.people.social_weight,
                             obstacle_mode=self.cfg.people.obstacle_mode,
                             goal_radius=self.cfg.people.goal_radius)
        self.generator = torch.Generator(device=self.device)
        self.generator.manual_seed(self.cfg.seed)
        self.angles = lidar.beam_angles(self.cfg.lidar.beams, self.device)
        self.state = self._empty_state()

    # ------------------------------------------------------------------ reset

    def _empty_state(self) -> SimState:
        b, p = self.batch_size, self.bank.num_people
        w = self.bank.ped_waypoints.shape[2]
        f = dict(device=self.device, dtype=torch.float32)
        zb = lambda *s: torch.zeros(*s, dtype=torch.bool, device=self.device)  # noqa: E731
        zl = lambda *s: torch.zeros(*s, dtype=torch.long, device=self.device)  # noqa: E731
        return SimState(
            scenario=zl(b), t=torch.zeros(b, **f), steps=zl(b), pose=torch.zeros(b, 3, **f),
            vel=torch.zeros(b, 2, **f), goal=torch.zeros(b, 2, **f), time_limit=torch.ones(b, **f),
            ped_mask=zb(b, p), ped_pos=torch.zeros(b, p, 2, **f), ped_vel=torch.zeros(b, p, 2, **f),
            ped_waypoints=torch.zeros(b, p, w, 2, **f), ped_n_waypoints=torch.ones(b, p, dtype=torch.long,
                                                                                    device=self.device),
            ped_wp_idx=zl(b, p), ped_cyclic=zb(b, p), ped_speed=torch.zeros(b, p, **f),
            ped_radius=torch.full((b, p), 0.35, **f), ped_static=zb(b, p), ped_delay=torch.zeros(b, p, **f),
            path=torch.zeros(b, 2, 2, **f), path_len=torch.ones(b, dtype=torch.long, device=self.device),
            path_progress=zl(b), collided_wall=zb(b), collided_person=zb(b), reached=zb(b), timed_out=zb(b),
        )

    def _uniform(self, keys: Tensor | None, shape, lo: Tensor | float, hi: Tensor | float) -> Tensor:
        """U(lo, hi) of ``shape`` [n, ...]; with ``keys`` [n] (ids 0..K-1) rows of one key share their draw."""
        if keys is None:
            u = torch.rand(shape, generator=self.generator, device=self.device)
        else:  # one draw per key, shared by every row of that key
            u = torch.rand((int(keys.max()) + 1, *shape[1:]), generator=self.generator, device=self.device)[keys]
        return lo + (hi - lo) * u

    def _keep_free(self, candidate: Tensor, nominal: Tensor, clearance: Tensor | float) -> Tensor:
        """Jittered points that land in a wall or inside a solid box fall back to the nominal point (deep inside a
        large box the distance to its edges is large; the distance field, 0 inside boxes, is not)."""
        ok = (obstacle_distance(candidate, self.wt.segments, self.wt.circles) > clearance) & \
            self.wt.inside_bounds(candidate) & (self.wt.distance_at(candidate) > 0)
        return torch.where(ok.unsqueeze(-1), candidate, nominal)

    def reset(self, mask: Tensor | None = None, scenario: Tensor | None = None, draw: Tensor | None = None
              ) -> SimState:
        """Reset the rows where ``mask`` [B] is true (all rows if None) to scenarios ``scenario`` [B]
        (bank indices; default: drawn uniformly), resampling the scenarios' randomisation ranges.

        ``draw`` [B] (ids >= 0) pairs rows: rows with the same id get the same randomisation draw, so an
        evaluation can run several methods on exactly the same episodes (id = scenario x run)."""
        b = self.batch_size
        mask = torch.ones(b, dtype=torch.bool, device=self.device) if mask is None else mask.to(self.device)
        rows = mask.nonzero().squeeze(-1)
        if rows.numel() == 0:
            return self.state
        n = rows.numel()
        if scenario is None:
            sc = torch.randint(len(self.bank), (n,), generator=self.generator, device=self.device)
        else:
            scenario = torch.as_tensor(scenario, device=self.device).long().expand(b)
            sc = scenario[rows]
        keys = None
        if draw is not None:
            ids = torch.as_tensor(draw, device=self.device).long().expand(b)[rows]
            keys = torch.unique(ids, return_inverse=True)[1]  # ids -> 0..K-1
        return self._reset_rows(rows, sc, keys)

    def _reset_rows(self, rows: Tensor, sc: Tensor, keys: Tensor | None) -> SimState:
        n = rows.numel()
        bk = self.bank
        p, w = bk.num_people, bk.ped_waypoints.shape[2]
        radius = self.cfg.robot.radius

        nominal_start = bk.start[sc]
        j = bk.start_jitter[sc].unsqueeze(-1)
        start_xy = self._keep_free(nominal_start[:, :2] + self._uniform(keys, (n, 2), -j, j), nominal_start[:, :2],
                                   radius + 0.05)
        yj = bk.start_yaw_jitter[sc]
        yaw = wrap_angle(nominal_start[:, 2] + self._uniform(keys, (n,), -yj, yj))
        gj = bk.goal_jitter[sc].unsqueeze(-1)
        goal = self._keep_free(bk.goal[sc] + self._uniform(keys, (n, 2), -gj, gj), bk.goal[sc], radius + 0.05)

        pj = bk.ped_jitter[sc].view(n, 1, 1)
        # a jittered person point keeps the clearance walls hold walkers at, or falls back to nominal
        ped_clear = 0.6
        ped_start = self._keep_free(bk.ped_start[sc] + self._uniform(keys, (n, p, 2), -pj, pj), bk.ped_start[sc],
                                    ped_clear)
        pj4 = pj.unsqueeze(-1)
        wps = self._keep_free(bk.ped_waypoints[sc] + self._uniform(keys, (n, p, w, 2), -pj4, pj4),
                              bk.ped_waypoints[sc], ped_clear)
        scale = self._uniform(keys, (n, p), bk.speed_lo[sc].unsqueeze(-1), bk.speed_hi[sc].unsqueeze(-1))
        delay = bk.ped_delay[sc] + self._uniform(keys, (n, p), 0.0, bk.delay_jitter[sc].unsqueeze(-1))

        paths = []
        for s, g, k in zip(start_xy.cpu().double().numpy(), goal.cpu().double().numpy(), sc.tolist(), strict=True):
            try:
                paths.append(self.planner.plan(s, g))
            except PathError as e:  # a world file's goal walled off from its start: say which scenario
                raise PathError(f"scenario {bk.names[k]!r}: {e}") from None
        new_path, new_len = pad_paths(paths, self.device)

        st = self.state
        st.path, new_path = _pad_to_common(st.path, new_path)
        put = lambda dst, val: dst.index_copy_(0, rows, val.to(dst.dtype))  # noqa: E731
        put(st.scenario, sc)
        put(st.t, torch.zeros(n, device=self.device))
        put(st.steps, torch.zeros(n, dtype=torch.long, device=self.device))
        put(st.pose, torch.cat((start_xy, yaw.unsqueeze(-1)), -1))
        put(st.vel, torch.zeros(n, 2, device=self.device))
        put(st.goal, goal)
        put(st.time_limit, bk.time_limit[sc])
        put(st.ped_mask, bk.ped_mask[sc])
        put(st.ped_pos, ped_start)
        put(st.ped_vel, torch.zeros(n, p, 2, device=self.device))
        put(st.ped_waypoints, wps)
        put(st.ped_n_waypoints, bk.ped_n_waypoints[sc])
        put(st.ped_wp_idx, torch.zeros(n, p, dtype=torch.long, device=self.device))
        put(st.ped_cyclic, bk.ped_cyclic[sc])
        put(st.ped_speed, bk.ped_speed[sc] * scale)
        put(st.ped_radius, bk.ped_radius[sc])
        put(st.ped_static, bk.ped_static[sc])
        put(st.ped_delay, delay)
        put(st.path, new_path)
        put(st.path_len, new_len)
        put(st.path_progress, torch.zeros(n, dtype=torch.long, device=self.device))
        for flag in (st.collided_wall, st.collided_person, st.reached, st.timed_out):
            put(flag, torch.zeros(n, dtype=torch.bool, device=self.device))
        return st

    # ------------------------------------------------------------------ step

    def robot_world_velocity(self, pose: Tensor | None = None, vel: Tensor | None = None) -> Tensor:
        """World-frame velocity vector [B,2] of the robot (the SFM needs it in the world frame)."""
        pose = self.state.pose if pose is None else pose
        vel = self.state.vel if vel is None else vel
        return vel[:, :1] * torch.stack((torch.cos(pose[:, 2]), torch.sin(pose[:, 2])), -1)

    def standing(self, st: SimState | None = None) -> Tensor:
        """[B,P] bool: people who stand still this step (``behaviour: static``, or still waiting out their
        start ``delay``); the simulator keeps them in place and the planner's prediction does too."""
        st = self.state if st is None else st
        return st.ped_static | (st.t.unsqueeze(-1) < st.ped_delay)

    def pedestrian_forces(self, st: SimState) -> Tensor:
        """Total SFM force [B,P,2] on each pedestrian: goal + social + obstacles (+ the robot)."""
        b, p = st.ped_mask.shape
        target = st.ped_waypoints.gather(2, st.ped_wp_idx.view(b, p, 1, 1).expand(b, p, 1, 2)).squeeze(2)
        waiting = self.standing(st)
        target = torch.where(waiting.unsqueeze(-1), st.ped_pos, target)  # inside goal radius: brake
        force = goal_force(st.ped_pos, st.ped_vel, target, st.ped_speed, self.sfm)

        mode = self.cfg.people.robot_mode
        pos, vel = st.ped_pos, st.ped_vel
        # each unordered pedestrian pair once (the force is antisymmetric)
        sx, sy = mutual_social_force(pos[..., 0], pos[..., 1], vel[..., 0], vel[..., 1], st.ped_mask, self.sfm,
                                     upper_pairs(p, self.device))
        if mode in ("agent", "both"):
            robot_vel = self.robot_world_velocity(st.pose, st.vel)
            rx, ry, _, _ = robot_on_people_xy(st.pose[:, 0], st.pose[:, 1], robot_vel[:, 0], robot_vel[:, 1],
                                              pos[..., 0], pos[..., 1], vel[..., 0], vel[..., 1], st.ped_mask,
                                              self.sfm)
            sx, sy = sx + rx, sy + ry
        force = force + torch.stack((sx, sy), -1)

        pts = [nearest_wall_points(st.ped_pos, self.wt)]
        if self.wt.circles.shape[0]:
            pts.append(nearest_on_circles(st.ped_pos, self.wt.circles))
        points = torch.cat(pts, dim=-2)  # [B,P,K,2]
        walls = obstacle_force(st.ped_pos, st.ped_radius, points, None, self.sfm)
        if mode in ("obstacle", "both") and self.sfm.obstacle_mode == "nearest":
            # one closest obstacle for each person, a wall or the robot (HuNavSim hands lightsfm one
            # closest obstacle point per pedestrian over every model of the world)
            d_wall = torch.linalg.vector_norm(st.ped_pos.unsqueeze(-2) - points, dim=-1).amin(-1)
            robot_reach = self.cfg.robot.radius + float(self.cfg.people.robot_clearance)
            d_robot = torch.linalg.vector_norm(st.ped_pos - st.pose[:, None, :2], dim=-1) - robot_reach
            force = force + torch.where((d_robot < d_wall).unsqueeze(-1), self.robot_obstacle_force(st), walls)
        else:  # sum / mean: the robot's push is added to the walls' (the same operations as before nearest)
            force = force + walls
            if mode in ("obstacle", "both"):
                force = force + self.robot_obstacle_force(st)
        return torch.where(st.ped_mask.unsqueeze(-1), force, torch.zeros_like(force))

    def robot_obstacle_force(self, st: SimState) -> Tensor:
        """Force [B,P,2] of the robot, as an obstacle, on each pedestrian: the SFM obstacle repulsion from the
        nearest point of the robot's circle plus an evasive part ``robot_evasion`` times as strong, turned
        to the pedestrian's right of the robot (docs/planner.md, "Pedestrians and the robot")."""
        b = st.pose.shape[0]
        circle = torch.cat((st.pose[:, None, :2], torch.full((b, 1, 1), self.cfg.robot.radius, device=self.device)),
                           -1)
        f = obstacle_force(st.ped_pos, st.ped_radius + float(self.cfg.people.robot_clearance),
                           _nearest_on_batched_circle(st.ped_pos, circle), None, self.sfm)
        k = float(self.cfg.people.robot_evasion)
        if k:
            # f points from the robot to the person; the person's right, facing the robot, is f turned +90 deg
            f = f + k * torch.stack((-f[..., 1], f[..., 0]), -1)
        return f

    def step(self, cmd: Tensor) -> SimState:
        """Advance every row by ``dt`` under robot command ``cmd`` [B,2] (v, w); returns the state.

        Rows that are already done are frozen until they are reset."""
        st, cfg, dt = self.state, self.cfg, self.cfg.dt
        rc = cfg.robot
        active = ~st.done
        cmd = cmd.to(self.device, torch.float32)
        target = torch.stack((cmd[:, 0].clamp(0.0, rc.v_max), cmd[:, 1].clamp(-rc.w_max, rc.w_max)), -1)
        acc = torch.tensor([rc.acc_v * dt, rc.acc_w * dt], device=self.device)
        vel = st.vel + (target - st.vel).clamp(-acc, acc)
        heading = st.pose[:, 2] + 0.5 * vel[:, 1] * dt  # midpoint integration of the unicycle
        pose = torch.stack((st.pose[:, 0] + vel[:, 0] * torch.cos(heading) * dt,
                            st.pose[:, 1] + vel[:, 0] * torch.sin(heading) * dt,
                            wrap_angle(st.pose[:, 2] + vel[:, 1] * dt)), -1)

        # pedestrians (forces from the state at the start of the step)
        force = self.pedestrian_forces(st)
        ped_vel = st.ped_vel + force * dt
        speed = torch.linalg.vector_norm(ped_vel, dim=-1, keepdim=True)
        ped_vel = ped_vel * (st.ped_speed.unsqueeze(-1) / speed.clamp(min=1e-9)).clamp(max=1.0)
        frozen = self.standing(st) | ~st.ped_mask
        ped_vel = torch.where(frozen.unsqueeze(-1), torch.zeros_like(ped_vel), ped_vel)
        ped_pos = st.ped_pos + ped_vel * dt
        blocked = crosses_segments(st.ped_pos, ped_pos, self.wt.segments)  # never through a wall
        ped_pos = torch.where(blocked.unsqueeze(-1), st.ped_pos, ped_pos)
        ped_vel = torch.where(blocked.unsqueeze(-1), torch.zeros_like(ped_vel), ped_vel)

        # waypoint switching
        b, p = st.ped_mask.shape
        target_wp = st.ped_waypoints.gather(2, st.ped_wp_idx.view(b, p, 1, 1).expand(b, p, 1, 2)).squeeze(2)
        arrived = torch.linalg.vector_norm(target_wp - ped_pos, dim=-1) < self.sfm.goal_radius
        nxt = st.ped_wp_idx + 1
        nxt = torch.where(st.ped_cyclic, nxt % st.ped_n_waypoints, nxt.clamp(max=st.ped_n_waypoints - 1))
        wp_idx = torch.where(arrived & ~frozen, nxt, st.ped_wp_idx)

        a1, a2, a3 = active.unsqueeze(-1), active.view(b, 1, 1), active.view(b, 1)
        st.pose = torch.where(a1, pose, st.pose)
        st.vel = torch.where(a1, vel, st.vel)
        st.ped_pos = torch.where(a2, ped_pos, st.ped_pos)
        st.ped_vel = torch.where(a2, ped_vel, st.ped_vel)
        st.ped_wp_idx = torch.where(a3, wp_idx, st.ped_wp_idx)
        st.t = torch.where(active, st.t + dt, st.t)
        st.steps = torch.where(active, st.steps + 1, st.steps)
        _, st.path_progress = lookahead(st.pose[:, :2], st.path, st.path_len, st.path_progress, 2.0)

        clearance = obstacle_distance(st.pose[:, :2], self.wt.segments, self.wt.circles)
        wall = wall_contact(clearance, rc.radius, cfg.wall_margin) | ~self.wt.inside_bounds(st.pose[:, :2])
        person = person_contact(st.pose[:, 0], st.pose[:, 1], st.ped_pos[..., 0], st.ped_pos[..., 1], rc.radius,
                                st.ped_radius, cfg.person_margin, st.ped_mask).any(-1)
        reached = torch.linalg.vector_norm(st.goal - st.pose[:, :2], dim=-1) < cfg.goal_tolerance
        st.collided_wall |= active & wall
        st.collided_person |= active & person
        st.reached |= active & reached & ~wall & ~person
        st.timed_out |= active & (st.t >= st.time_limit - 1e-6) & ~st.done
        return st

    # ------------------------------------------------------------------ sensing

    def person_gaps(self, st: SimState | None = None) -> Tensor:
        """Robot-person distance minus both radii [B,P]; inf for empty slots."""
        st = self.state if st is None else st
        d = torch.linalg.vector_norm(st.ped_pos - st.pose[:, None, :2], dim=-1)
        gap = d - st.ped_radius - self.cfg.robot.radius
        return torch.where(st.ped_mask, gap, torch.full_like(gap, float("inf")))

    def scan(self) -> Tensor:
        """LiDAR ranges [B,R] at the current state."""
        st, lc = self.state, self.cfg.lidar
        return lidar.scan(st.pose, self.wt.segments, self.wt.circles, st.ped_pos, st.ped_radius, st.ped_mask,
                          self.angles, lc.max_range, lc.noise_std, self.generator)

    def laser_points(self, ranges: Tensor) -> tuple[Tensor, Tensor]:
        return lidar.points(self.state.pose, ranges, self.angles, self.cfg.lidar.max_range)

    def social_work(self, ranges: Tensor, sfm: SFMParams | None = None) -> Tensor:
        """Social work [B] of the current step (robot social + obstacle force + forces on people),
        with the laser points within range as the robot's obstacle points."""
        return self.social_work_parts(ranges, sfm)[0]

    def social_work_parts(self, ranges: Tensor, sfm: SFMParams | None = None) -> tuple[Tensor, Tensor]:
        """(social work [B], its robot-obstacle share [B]): the paper's metric counts the obstacle force,
        the official code's reward does not, so the env needs both from one force evaluation."""
        st = self.state
        pts, mask = self.laser_points(ranges)
        _, robot_obs, _, work = robot_interaction(st.pose[:, :2], self.robot_world_velocity(),
                                                  self.cfg.robot.radius, st.ped_pos, st.ped_vel, st.ped_mask,
                                                  pts, mask, sfm or SFMParams())
        return work, torch.linalg.vector_norm(robot_obs, dim=-1)

    def waypoint(self, tolerance: float) -> Tensor:
        """Local waypoint [B,2] on the global path at ``tolerance`` ahead (does not move progress)."""
        wp, _ = lookahead(self.state.pose[:, :2], self.state.path, self.state.path_len,
                          self.state.path_progress, tolerance)
        return wp

    def replan(self, rows: Tensor, points: Tensor, mask: Tensor) -> Tensor:
        """Plan the global path again, from the current pose to the goal, for the rows of ``rows`` [B] bool,
        with obstacle points [B,K,2] (valid where ``mask`` [B,K]; e.g. the current scan's hits) blocking
        the grid besides the map (nav2's retry after a recovery re-runs its global planner). A row whose
        new plan fails keeps its path. Returns [B] bool: the rows that got a new path. Runs on the host,
        row by row like the plan at reset, and only for the rows asked for."""
        st = self.state
        idx = rows.nonzero().squeeze(-1).tolist()
        done = torch.zeros_like(rows, dtype=torch.bool)
        if not idx:
            return done
        pose = st.pose[:, :2].detach().cpu().double().numpy()
        goal = st.goal.detach().cpu().double().numpy()
        pts, m = points.detach().cpu().double().numpy(), mask.detach().cpu().numpy()
        new, got = [], []
        for i in idx:
            try:
                new.append(self.planner.plan_around(pose[i], goal[i], pts[i][m[i]], self.cfg.robot.radius))
                got.append(i)
            except PathError:
                pass
        if not got:
            return done
        paths, lengths = pad_paths(new, self.device)
        st.path, paths = _pad_to_common(st.path, paths)
        sel = torch.tensor(got, device=self.device)
        st.path[sel] = paths
        st.path_len[sel] = lengths
        st.path_progress[sel] = 0
        done[sel] = True
        return done

    def global_paths(self) -> list[np.ndarray]:
        st = self.state
        return [st.path[i, : int(st.path_len[i])].cpu().numpy() for i in range(self.batch_size)]


def check_world_scenarios_reachable(world: World, scenarios: Sequence[str | Scenario] | None,
                                    cfg: SimConfig) -> None:
    """Refuse, in one line naming the world file and scenario, a scenario of the world file (not a generated
    one: the generator keeps only reachable goals) whose goal no global path reaches from its start.

    Otherwise a walled-off goal is only found at the first reset that draws it, which in a training is
    a collector worker's, after the first evaluations. One A* per hand-made scenario (~10 ms each)."""
    chosen = list(world.scenarios.values()) if scenarios is None else [
        world.scenario(s) if isinstance(s, str) else s for s in scenarios]
    own = [s for s in chosen if world.scenarios.get(s.name) == s]
    if not own:
        return
    planner = GridPlanner(build_world_tensors(world, "cpu", cfg.map_resolution), cfg.robot.radius,
                          cfg.path.resolution, cfg.path.clearance_weight, cfg.path.clearance_scale)
    for s in own:
        try:
            planner.plan(np.asarray(s.start[:2], dtype=np.float64), np.asarray(s.goal, dtype=np.float64))
        except PathError as e:
            raise PathError(f"{world.path or world.name}: scenarios.{s.name}: {e}") from None


def _nearest_on_batched_circle(points: Tensor, circle: Tensor) -> Tensor:
    """Closest point on one circle per row: points [B,P,2], circle [B,1,3] -> [B,P,1,2]."""
    c = circle[:, :, :2]  # [B,1,2]
    diff = points - c
    dist = torch.linalg.vector_norm(diff, dim=-1, keepdim=True).clamp(min=1e-9)
    return (c + diff / dist * circle[:, :, 2:3]).unsqueeze(-2)


def _pad_to_common(a: Tensor, b: Tensor) -> tuple[Tensor, Tensor]:
    """Pad two padded-path tensors [B?,N,2] to the same N by repeating their last pose."""
    n = max(a.shape[1], b.shape[1])

    def pad(x: Tensor) -> Tensor:
        if x.shape[1] == n:
            return x
        return torch.cat((x, x[:, -1:].expand(x.shape[0], n - x.shape[1], 2)), 1)

    return pad(a), pad(b)
