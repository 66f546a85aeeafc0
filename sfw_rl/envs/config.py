"""Schemas of the env, reward and weight-range config groups (``conf/env``, ``conf/reward``, ``conf/weights``)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from sfw_rl.constants import SFW_WEIGHTS, WEIGHT_NAMES  # action order w_d, w_h, w_v, w_o, w_s


@dataclass
class WeightsConfig:
    """Ranges of the 5 planner weights the agent sets (paper Table 1), and the starting weights."""

    low: list[float] = field(default_factory=lambda: [0.1, 0.1, 0.1, 0.5, 0.5])
    high: list[float] = field(default_factory=lambda: [1.5, 1.0, 1.0, 3.0, 3.0])
    initial: list[float] = field(default_factory=lambda: list(SFW_WEIGHTS))

    def validate(self) -> None:
        for name in ("low", "high", "initial"):
            v = getattr(self, name)
            if len(v) != 5:
                raise ValueError(f"weights.{name}: expected 5 values {WEIGHT_NAMES}, got {len(v)}")
            if any(not math.isfinite(x) or x < 0 for x in v):
                raise ValueError(f"weights.{name}: weights must be finite and >= 0, got {list(v)}")
        for i, n in enumerate(WEIGHT_NAMES):
            if self.low[i] > self.high[i]:
                raise ValueError(f"weights.low[{i}] ({n}) = {self.low[i]} is above weights.high[{i}] = {self.high[i]}")
            if not self.low[i] <= self.initial[i] <= self.high[i]:
                raise ValueError(f"weights.initial[{i}] ({n}) = {self.initial[i]} lies outside "
                                 f"[{self.low[i]}, {self.high[i]}]")


@dataclass
class RewardConfig:
    """Reward coefficients (paper section 3.2) and the optional terms of the official code."""

    c_d: float = 10.0  # progress toward the local goal
    c_h: float = 0.4  # heading toward the local goal
    c_v: float = 0.8  # speed (the paper gives no value; the official code uses 0.8)
    c_o: float = 2.0  # LiDAR clearance
    c_p: float = 2.0  # closest person (penalty)
    c_s: float = 2.5  # social work (penalty)
    collision: float = -400.0
    goal_bonus: float = 0.0
    timeout_penalty: float = 0.0
    local_goal_distance: float = 2.0  # the local goal lies this far ahead on the global path
    proximity_cap: float = 2.5  # r_p = min(1 / d_p, cap)
    # the official code's two choices (defaults): only people within person_range count in r_p, and
    # the social work of r_s leaves out the robot's obstacle force (that force is ~0.27 per planner cycle on
    # average in the training world, two thirds of the social work, so with it r_s punishes corridors, not
    # people; docs/model.md). The SW metric always counts it.
    person_range: float = 5.0  # r_p = 0 when the closest person is further (inf: any distance)
    social_obstacle: bool = False  # True: r_s also counts the robot's obstacle force (this project before)
    social_scale: float = 1.0  # r_s = min(scale * social work, cap)
    social_cap: float = 1e9

    def validate(self) -> None:
        """Every coefficient finite (a NaN turns every reward into NaN, and the critic with it; only
        ``person_range`` and ``social_cap`` may be inf: no limit) and the distances and caps > 0."""
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float) and not (math.isfinite(v) or (v == math.inf and f.name in _MAY_BE_INF)):
                raise ValueError(f"reward.{f.name}: must be a finite number, got {v}")
        for name in ("local_goal_distance", "proximity_cap", "person_range", "social_cap"):
            if not getattr(self, name) > 0:
                raise ValueError(f"reward.{name}: must be > 0, got {getattr(self, name)}")


_MAY_BE_INF = ("person_range", "social_cap")


@dataclass
class EnvConfig:
    """How the RL env wraps simulator and planner."""

    batch_size: int = 16
    agent_period: float = 0.5  # seconds per agent step (2 Hz)
    people_observed: int = 4
    people_range: float = 5.0  # people further away are padded at this distance
    goal_distance_scale: float = 20.0  # normalises the goal distance for the networks
    # append the robot's v, w and time stood still to the paper's 59 values (envs/observation.py says why)
    observe_motion: bool = True
    stall_speed: float = 0.05  # m/s: the robot counts as standing still below this speed
    stall_scale: float = 10.0  # s: the stall time's normalisation saturates here (nav2's progress window)

    def validate(self, sim_dt: float, planner_rate_hz: float) -> None:
        if self.batch_size < 1:
            raise ValueError(f"env.batch_size: must be >= 1, got {self.batch_size}")
        if not self.stall_speed >= 0 or not self.stall_scale > 0:
            raise ValueError(f"env.stall_speed / env.stall_scale: must be >= 0 / > 0, got {self.stall_speed} / "
                             f"{self.stall_scale}")
        if not 0 < self.agent_period < math.inf:
            raise ValueError(f"env.agent_period: must be > 0 and finite, got {self.agent_period}")
        if self.people_observed < 0:
            raise ValueError(f"env.people_observed: must be >= 0, got {self.people_observed}")
        for name in ("people_range", "goal_distance_scale"):
            if not 0 < getattr(self, name) < math.inf:
                raise ValueError(f"env.{name}: must be > 0 and finite, got {getattr(self, name)}")
        plan_period = 1.0 / planner_rate_hz
        for name, value, unit in (("planner.rate_hz period", plan_period, sim_dt),
                                  ("env.agent_period", self.agent_period, plan_period)):
            ratio = value / unit
            if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
                raise ValueError(f"{name} = {value:g} s is not a whole multiple of {unit:g} s "
                                 "(the planner period must divide the agent step, and the sim step the planner's)")
