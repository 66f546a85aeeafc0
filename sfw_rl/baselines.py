"""Hand-made weight policies and bounds the learned policy is compared with (``evaluate`` methods).

- ``stall_rule``: the best static weights, except that once the robot has stood still for ``after`` seconds
  the social weight drops to ``social`` for ``hold`` seconds. It is the simplest adaptation there is (one
  feature, one switch), so a learned policy that cannot beat it has not learned to adapt.
- ``oracle_static``: for each scenario, the best weight set of a stated grid on that scenario (highest
  success over its runs, ties to the shorter mean time). No single static tuning can do better on the grid,
  so it bounds what tuning fixed weights could reach; it is not a method a robot could run, and tables mark
  it as such.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
from tensordict import TensorDictBase

from sfw_rl.constants import SFW_WEIGHTS, STATIC_BEST_WEIGHTS


@dataclass
class StallRuleConfig:
    """``evaluate``'s ``stall_rule`` method."""

    weights: list[float] = field(default_factory=lambda: list(STATIC_BEST_WEIGHTS))  # while moving
    social: float = 0.5  # social weight while the rule is on
    after: float = 1.5  # seconds stood still (slower than env.stall_speed) before it switches on
    hold: float = 3.0  # seconds it stays on once switched

    def validate(self) -> None:
        if len(self.weights) != 5 or any(w < 0 for w in self.weights):
            raise ValueError(f"stall_rule.weights: expected 5 weights >= 0, got {list(self.weights)}")
        if self.social < 0 or self.after < 0 or self.hold <= 0:
            raise ValueError("stall_rule.social / after / hold: must be >= 0 / >= 0 / > 0, got "
                             f"{self.social} / {self.after} / {self.hold}")


class StallRule:
    """The stall rule over ``B`` rows, reading the env's own stall clock (``SFWEnv.stalled``)."""

    def __init__(self, cfg: StallRuleConfig, env):
        self.cfg = cfg
        self.env = env
        b = env.batch_size[0]
        self.base = torch.tensor(cfg.weights, dtype=torch.float32, device=env.device).expand(b, 5)
        self.until = torch.full((b,), -1.0, device=env.device)  # the rule is on while t < until

    def __call__(self, td: TensorDictBase) -> torch.Tensor:
        t = self.env.sim.state.t
        start = self.env.stalled >= self.cfg.after - 1e-6
        self.until = torch.where(start & (t >= self.until), t + self.cfg.hold, self.until)
        on = t < self.until
        w = self.base.clone()
        w[:, 4] = torch.where(on, torch.full_like(t, self.cfg.social), w[:, 4])
        return w


def default_oracle_grid() -> list[list[float]]:
    """8 sets: the paper's SFW and the best static first four weights, each with social weight 0, 0.5, 1, 2
    (so the grid holds DWA, SFW and static_best themselves)."""
    return [[*base[:4], ws] for base in (SFW_WEIGHTS, STATIC_BEST_WEIGHTS) for ws in (0.0, 0.5, 1.0, 2.0)]


def oracle_choice(success: torch.Tensor, time: torch.Tensor, scenario: torch.Tensor, grid_index: torch.Tensor,
                  grid_size: int) -> torch.Tensor:
    """For the rows of one oracle (all [N]: success, episode time, scenario id, grid index), the grid index
    chosen for each row's scenario: most successes over its runs, ties to the shorter mean time of the
    successful runs, then to the lower index. Returns [N] bool: the rows of the chosen sets."""
    keep = torch.zeros_like(success, dtype=torch.bool)
    for s in scenario.unique():
        best = None
        for k in range(grid_size):
            rows = (scenario == s) & (grid_index == k)
            if not bool(rows.any()):
                continue
            ok = success[rows].float()
            t = time[rows][success[rows]]
            key = (float(ok.sum()), -float(t.mean()) if t.numel() else float("-inf"), -k)
            if best is None or key > best[0]:
                best = (key, rows)
        keep |= best[1]
    return keep
