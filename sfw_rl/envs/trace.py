"""The one record of an evaluated rollout: every planner cycle of every row, and the scene it ran in.

``run_episodes`` returns an :class:`~sfw_rl.envs.rollout.EpisodeBatch` whose ``trace`` is an
:class:`EpisodeTrace` (time-major ``[T, B, ...]`` tensors, one snapshot per planner cycle taken before the
cycle's command is applied, plus the final state) and whose ``scene`` is an :class:`BatchScene` (walls,
radii, beam angles, names: what a reader needs to draw or score the episode without the env). Metrics,
reports, plots, the policy analysis and the recordings read only these two, so none of them reaches into
a simulator, and a batch can outlive the env that produced it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING, Any

import torch
from torch import Tensor

if TYPE_CHECKING:
    from .sfw_env import SFWEnv

REWARD_PREFIX = "reward/"  # snapshot keys of the reward terms (held over the agent step's planner cycles)


@dataclass
class EpisodeTrace:
    """Every planner cycle of every row, stacked time-major: fields are ``[T, B, ...]``.

    ``active`` says whether a row's episode was still running at the snapshot (see
    :attr:`EpisodeBatch.valid <sfw_rl.envs.rollout.EpisodeBatch.valid>` for the snapshots that belong to it).
    The candidate fields are present only when the env traced candidates (recordings)."""

    t: Tensor  # [T,B] s, simulated time
    pose: Tensor  # [T,B,3] x, y, yaw
    vel: Tensor  # [T,B,2] v, w
    cmd: Tensor  # [T,B,2] the command the cycle applied (0 while a recovery holds the robot)
    people_pos: Tensor  # [T,B,P,2]
    people_vel: Tensor  # [T,B,P,2]
    people_mask: Tensor  # [T,B,P] bool, occupied slots
    weights: Tensor  # [T,B,5] the cost weights in force
    costs: Tensor  # [T,B,5] the chosen candidate's cost terms
    social_work: Tensor  # [T,B] the SW metric's work at the snapshot
    lidar: Tensor  # [T,B,L] ranges
    active: Tensor  # [T,B] bool
    collided_wall: Tensor  # [T,B] bool
    stalled: Tensor  # [T,B] s the robot had stood still
    recovery_event: Tensor  # [T,B] long, sfw_rl.planner.recovery event codes
    rewards: dict[str, Tensor]  # reward term -> [T,B], the agent step's value on each of its cycles
    candidates: Tensor | None = None  # [T,B,C,K,2] candidate rollouts
    candidate_costs: Tensor | None = None  # [T,B,C] total cost per candidate (inf: rejected)

    @classmethod
    def stack(cls, snapshots: list[dict[str, Tensor]]) -> EpisodeTrace:
        """Stack the env's per-cycle snapshot dicts (all with the same keys) into one trace."""
        first = snapshots[0]
        stacked = {k: torch.stack([s[k] for s in snapshots]) for k in first}
        rewards = {k.removeprefix(REWARD_PREFIX): stacked.pop(k) for k in list(stacked) if k.startswith(REWARD_PREFIX)}
        unknown = set(stacked) - {f.name for f in fields(cls)}
        if unknown:
            raise KeyError(f"EpisodeTrace.stack: unknown snapshot keys {sorted(unknown)}")
        return cls(**stacked, rewards=rewards)

    def map(self, fn: Callable[[Tensor], Any]) -> EpisodeTrace:
        """The same trace with ``fn`` applied to every tensor (e.g. a row selection, ``.cpu()``,
        ``.numpy()``); absent candidate fields stay ``None``."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "rewards"}
        out = {k: None if v is None else fn(v) for k, v in out.items()}
        return replace(self, **out, rewards={k: fn(v) for k, v in self.rewards.items()})

    def select(self, rows: Tensor | list[int]) -> EpisodeTrace:
        """The rows ``rows`` (indices), in that order."""
        idx = torch.as_tensor(rows, dtype=torch.long)
        return self.map(lambda x: x[:, idx.to(x.device)])

    def without_candidates(self) -> EpisodeTrace:
        return replace(self, candidates=None, candidate_costs=None)

    @property
    def valid(self) -> Tensor:
        """[T,B]: snapshots up to and including the first one taken after the episode ended."""
        first = torch.ones_like(self.active[:1])
        return torch.cat((first, self.active[:-1]), 0)


@dataclass
class BatchScene:
    """What every row of a batch shares: the world's geometry, the robot, the sensor and the names."""

    world: str
    scenario_names: list[str]  # indexed by EpisodeBatch.scenario
    walls: Tensor  # [S,4] wall segments x0, y0, x1, y1
    circles: Tensor  # [K,3] round obstacles x, y, r
    robot_radius: float  # m
    person_margin: float  # m, the simulator's robot-person contact gap
    goal_tolerance: float  # m
    beam_angles: Tensor  # [L] rad, robot frame
    lidar_max_range: float  # m
    planner_period: float  # s between snapshots

    @classmethod
    def of(cls, env: SFWEnv) -> BatchScene:
        sim = env.sim
        return cls(world=sim.world.name, scenario_names=list(sim.bank.names), walls=sim.wt.segments.clone(),
                   circles=sim.wt.circles.clone(), robot_radius=float(sim.cfg.robot.radius),
                   person_margin=float(sim.cfg.person_margin), goal_tolerance=float(sim.cfg.goal_tolerance),
                   beam_angles=sim.angles.clone(), lidar_max_range=float(sim.cfg.lidar.max_range),
                   planner_period=1.0 / float(env.parts.planner.rate_hz))
