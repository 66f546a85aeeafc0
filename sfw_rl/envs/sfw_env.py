"""``SFWEnv``: the SFW-SAC task as a batched TorchRL ``EnvBase``.

One env step is one agent decision (0.5 s by default): the action is the planner's 5 cost weights
[w_d, w_h, w_v, w_o, w_s]; in between, the SFW planner runs at its own rate in closed loop with the
simulator. All ``B`` rows step together as one tensor program; finished rows are reset by TorchRL's
partial ``_reset`` mask while the others go on.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Bounded, Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from sfw_rl.planner.config import PlannerConfig, with_sim_margins
from sfw_rl.planner.perception import perceive
from sfw_rl.planner.recovery import RETRY, Recovery
from sfw_rl.planner.sfw import SFWPlanner
from sfw_rl.sim import lidar
from sfw_rl.sim.config import SimConfig
from sfw_rl.sim.simulator import Simulator
from sfw_rl.sim.world import Scenario, World

from .config import EnvConfig, RewardConfig, WeightsConfig
from .observation import MotionScale, normalise, observation_size, observe
from .reward import TERMS, reward_terms
from .trace import REWARD_PREFIX

INFO_KEYS = (*TERMS, "social_work", "success", "collision", "timeout", "episode_time")


@dataclass
class EnvParts:
    """Everything an env is built from; picklable, so worker processes can rebuild the env."""

    world: World
    scenarios: Sequence[str | Scenario] | None = None
    sim: SimConfig = field(default_factory=SimConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)
    weights: WeightsConfig = field(default_factory=WeightsConfig)
    seed: int = 0


class SFWEnv(EnvBase):
    """Batched SFW-SAC environment (batch_size ``[B]``)."""

    batch_locked = True

    def __init__(self, parts: EnvParts, device: str | torch.device | None = None, clamp_actions: bool = True,
                 trace: bool = False, trace_candidates: bool = False):
        """``clamp_actions`` keeps weights inside the configured ranges (off for baselines such as DWA,
        whose social weight 0 lies below the agent's range); ``trace`` records every planner cycle for
        metrics and recordings, ``trace_candidates`` also the candidate rollouts (memory: T x B x C x K)."""
        cfg = parts.env
        device = torch.device(device or parts.sim.device)
        parts.weights.validate()
        cfg.validate(parts.sim.dt, parts.planner.rate_hz)
        super().__init__(device=device, batch_size=torch.Size([cfg.batch_size]))
        self.parts = parts
        sim_cfg = replace(parts.sim, seed=parts.seed)  # a copy: the caller's config stays as it was
        self.sim = Simulator(parts.world, sim_cfg, cfg.batch_size, parts.scenarios, device)
        self.planner = SFWPlanner(with_sim_margins(parts.planner, sim_cfg), self.sim.wt)
        self.recovery = Recovery(parts.planner, cfg.batch_size, device)
        self.planner_steps = round(cfg.agent_period * parts.planner.rate_hz)
        self.sim_steps_per_plan = round(1.0 / (parts.planner.rate_hz * sim_cfg.dt))
        f = dict(device=device, dtype=torch.float32)
        self.w_low = torch.tensor(parts.weights.low, **f)
        self.w_high = torch.tensor(parts.weights.high, **f)
        self.w_init = torch.tensor(parts.weights.initial, **f)
        self.prev_weights = self.w_init.expand(cfg.batch_size, 5).clone()
        self.ep_return = torch.zeros(cfg.batch_size, **f)
        self.stalled = torch.zeros(cfg.batch_size, **f)  # seconds the robot has stood still (observe_motion)
        robot = parts.sim.robot
        self.motion_scale = MotionScale(robot.v_max, robot.w_max, cfg.stall_scale) if cfg.observe_motion else None
        self.clamp_actions = clamp_actions
        self.trace_enabled = trace or trace_candidates
        self.trace_candidates = trace_candidates
        self.snapshots: list[dict[str, torch.Tensor]] = []  # one per planner cycle (EpisodeTrace.stack)
        self.fixed_scenarios: torch.Tensor | None = None
        self.fixed_draws: torch.Tensor | None = None  # paired randomisation ids for the next reset (Simulator.reset)
        self._make_specs()

    # ------------------------------------------------------------------ specs

    def _make_specs(self) -> None:
        b = self.batch_size
        n_obs = observation_size(self.parts.env.people_observed, self.sim.cfg.lidar.sectors,
                                 self.parts.env.observe_motion)
        self.obs_size = n_obs
        info = Composite({k: Unbounded(shape=(*b, 1), device=self.device) for k in INFO_KEYS}, shape=b,
                         device=self.device)
        self.observation_spec = Composite(
            observation=Unbounded(shape=(*b, n_obs), device=self.device),
            observation_raw=Unbounded(shape=(*b, n_obs), device=self.device),
            info=info,
            shape=b,
            device=self.device,
        )
        self.action_spec = Bounded(low=self.w_low.expand(*b, 5), high=self.w_high.expand(*b, 5),
                                   shape=(*b, 5), device=self.device)
        self.reward_spec = Unbounded(shape=(*b, 1), device=self.device)
        self.done_spec = Composite(
            done=Categorical(2, shape=(*b, 1), dtype=torch.bool, device=self.device),
            terminated=Categorical(2, shape=(*b, 1), dtype=torch.bool, device=self.device),
            truncated=Categorical(2, shape=(*b, 1), dtype=torch.bool, device=self.device),
            shape=b,
            device=self.device,
        )

    # ------------------------------------------------------------------ helpers

    def _observation(self, ranges: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        st, cfg = self.sim.state, self.parts.env
        sectors = lidar.sectors(ranges, self.sim.cfg.lidar.sectors)
        motion = torch.cat((st.vel[:, :2], self.stalled[:, None]), -1) if cfg.observe_motion else None
        raw = observe(st.pose, st.goal, self.prev_weights, st.ped_pos, st.ped_vel, st.ped_mask, sectors,
                      cfg.people_observed, cfg.people_range, motion)
        norm = normalise(raw, self.w_low, self.w_high, cfg.people_observed, cfg.people_range,
                         self.sim.cfg.lidar.max_range, cfg.goal_distance_scale, self.motion_scale)
        return norm, raw

    def _empty_info(self) -> TensorDict:
        return TensorDict({k: torch.zeros(*self.batch_size, 1, device=self.device) for k in INFO_KEYS},
                          batch_size=self.batch_size, device=self.device)

    # ------------------------------------------------------------------ EnvBase API

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = None
        if tensordict is not None and "_reset" in tensordict.keys():
            mask = tensordict.get("_reset").reshape(self.batch_size)
        all_rows = mask is None or bool(mask.all())
        self.sim.reset(None if all_rows else mask, self.fixed_scenarios, self.fixed_draws)
        if all_rows:
            self.snapshots = []
        m = torch.ones(self.batch_size, dtype=torch.bool, device=self.device) if mask is None else mask
        self.recovery.reset(m, self.sim.state.pose[:, :2], self.sim.state.t)
        self.prev_weights = torch.where(m.unsqueeze(-1), self.w_init, self.prev_weights)
        self.ep_return = torch.where(m, torch.zeros_like(self.ep_return), self.ep_return)
        self.stalled = torch.where(m, torch.zeros_like(self.stalled), self.stalled)
        obs, raw = self._observation(self.sim.scan())
        done = torch.zeros(*self.batch_size, 1, dtype=torch.bool, device=self.device)
        return TensorDict(
            {"observation": obs, "observation_raw": raw, "info": self._empty_info(), "done": done,
             "terminated": done.clone(), "truncated": done.clone()},
            batch_size=self.batch_size, device=self.device,
        )

    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        sim, st = self.sim, self.sim.state
        weights = tensordict.get("action").to(self.device)
        if self.clamp_actions:
            weights = torch.maximum(torch.minimum(weights, self.w_high), self.w_low)
        rcfg = self.parts.reward
        local_goal = sim.waypoint(rcfg.local_goal_distance)
        prev_dist = torch.linalg.vector_norm(local_goal - st.pose[:, :2], dim=-1)
        work = torch.zeros(self.batch_size, device=self.device)  # the SW metric's work
        scored = torch.zeros(self.batch_size, device=self.device)  # the work r_s scores (reward.social_obstacle)
        plan_period = 1.0 / self.parts.planner.rate_hz
        for _ in range(self.planner_steps):
            ranges = sim.scan()
            step_work, obstacle_share = sim.social_work_parts(ranges, self.planner.sfm)
            work = work + step_work
            scored = scored + (step_work if rcfg.social_obstacle else (step_work - obstacle_share).clamp(min=0.0))
            still = sim.state.vel[:, 0].abs() < self.parts.env.stall_speed
            self.stalled = torch.where(still, self.stalled + plan_period, torch.zeros_like(self.stalled))
            hold, event = self.recovery_step(ranges)
            out = self._plan(perceive(sim, ranges, self.parts.planner), weights)
            cmd = self.recovery.command(out.cmd, hold, sim.state.pose, ranges, sim.state.t)
            if self.trace_enabled:
                self._record(cmd, out.costs, weights, step_work, ranges)
                self.snapshots[-1]["recovery_event"] = event.clone()
                if self.trace_candidates:
                    self.snapshots[-1]["candidates"] = out.trajectories.float()
                    self.snapshots[-1]["candidate_costs"] = out.total[:, : out.trajectories.shape[1]].float()
            for _ in range(self.sim_steps_per_plan):
                sim.step(cmd)
        work = work / self.planner_steps
        scored = scored / self.planner_steps
        ranges = sim.scan()
        st = sim.state
        dist = torch.linalg.vector_norm(local_goal - st.pose[:, :2], dim=-1)
        person = torch.linalg.vector_norm(st.ped_pos - st.pose[:, None, :2], dim=-1)
        person = torch.where(st.ped_mask, person, torch.full_like(person, float("inf"))).amin(-1) \
            if st.ped_mask.shape[1] else torch.full_like(dist, float("inf"))
        terms = reward_terms(rcfg, prev_dist, dist, st.pose, local_goal, st.vel[:, 0], self.sim.cfg.robot.v_max,
                             ranges.amin(-1), self.sim.cfg.lidar.max_range, person, scored, st.collided, st.reached,
                             st.timed_out)
        self.prev_weights = weights
        obs, raw = self._observation(ranges)
        reward = terms.pop("reward")
        self.ep_return = self.ep_return + reward
        if self.trace_enabled:  # the agent step's reward terms, held over its planner cycles
            for snap in self.snapshots[-self.planner_steps:]:
                snap.update({f"{REWARD_PREFIX}{k}": v for k, v in terms.items()} | {f"{REWARD_PREFIX}total": reward})
        info = {k: v.unsqueeze(-1) for k, v in terms.items()}
        info["social_work"] = work.unsqueeze(-1)
        info["success"] = (st.reached & ~st.collided).float().unsqueeze(-1)
        info["collision"] = st.collided.float().unsqueeze(-1)
        info["timeout"] = st.timed_out.float().unsqueeze(-1)
        info["episode_time"] = st.t.clone().unsqueeze(-1)  # a copy: resets zero the clock in place
        terminated = (st.collided | st.reached).unsqueeze(-1)
        truncated = (st.timed_out & ~st.collided & ~st.reached).unsqueeze(-1)
        return TensorDict(
            {"observation": obs, "observation_raw": raw, "reward": reward.unsqueeze(-1),
             "info": TensorDict(info, batch_size=self.batch_size, device=self.device),
             "done": terminated | truncated, "terminated": terminated, "truncated": truncated},
            batch_size=self.batch_size, device=self.device,
        )

    def recovery_step(self, ranges: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """nav2's progress checker and recovery for this planner cycle (:class:`Recovery`): the rows to
        stop, and each row's event; rows that retry get a new global path around what the scan shows."""
        sim = self.sim
        st = sim.state
        hold, event = self.recovery.update(st.pose[:, :2], st.t, ~st.done)
        retry = event == RETRY
        if bool(retry.any()):
            pts, hit = sim.laser_points(ranges)
            near = torch.linalg.vector_norm(pts - st.pose[:, None, :2], dim=-1) <= self.parts.planner.obstacle_max_range
            sim.replan(retry, pts, hit & near)
        return hold, event

    def _plan(self, inp, weights: torch.Tensor):
        """Plan for the rows still running only: finished rows are frozen until reset, so an evaluation
        whose episodes end at different times stops paying for the finished ones."""
        active = ~self.sim.state.done
        n_active = int(active.sum())
        if n_active == active.numel():
            return self.planner.plan(inp, weights, self.trace_candidates)
        rows = active.nonzero().squeeze(-1)
        b = active.numel()
        if n_active == 0:
            sub = self.planner.plan(inp.index(slice(0, 1)), weights[:1], self.trace_candidates)
            rows = rows[:0]
        else:
            sub = self.planner.plan(inp.index(rows), weights[rows], self.trace_candidates)

        def full(x: torch.Tensor | None, fill: float = 0.0) -> torch.Tensor | None:
            if x is None:
                return None
            out = torch.full((b, *x.shape[1:]), fill, dtype=x.dtype, device=x.device)
            out[rows] = x[: rows.numel()]
            return out

        return replace(sub, cmd=full(sub.cmd), costs=full(sub.costs), total=full(sub.total, float("inf")),
                       valid=full(sub.valid), chosen=full(sub.chosen, -1), source=full(sub.source),
                       terms=full(sub.terms), trajectories=full(sub.trajectories))

    def _record(self, cmd: torch.Tensor, costs: torch.Tensor, weights: torch.Tensor, work: torch.Tensor,
                ranges: torch.Tensor) -> None:
        """Snapshot of every row at a planner cycle (before the command is applied), for metrics and logs."""
        st = self.sim.state
        self.snapshots.append({
            "t": st.t.clone(), "pose": st.pose.clone(), "vel": st.vel.clone(), "cmd": cmd.clone(),
            "people_pos": st.ped_pos.clone(), "people_vel": st.ped_vel.clone(), "people_mask": st.ped_mask.clone(),
            "weights": weights.clone(), "costs": costs.clone(), "social_work": work.clone(),
            "lidar": ranges.clone(), "active": ~st.done, "collided_wall": st.collided_wall.clone(),
            "stalled": self.stalled.clone(),
        })

    def _record_final(self) -> None:
        """The state after the last step, so traces end with each episode's final pose."""
        last = self.snapshots[-1]
        ranges = self.sim.scan()
        self._record(torch.zeros_like(last["cmd"]), torch.zeros_like(last["costs"]), last["weights"],
                     self.sim.social_work(ranges, self.planner.sfm), ranges)
        self.snapshots[-1]["recovery_event"] = torch.zeros_like(last["recovery_event"])
        self.snapshots[-1].update({k: torch.zeros_like(v) for k, v in last.items() if k not in self.snapshots[-1]})

    def _set_seed(self, seed: int | None) -> None:
        if seed is not None:
            self.sim.generator.manual_seed(int(seed))
