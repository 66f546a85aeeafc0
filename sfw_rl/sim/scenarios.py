"""A bank of scenarios as padded tensors, so that any mix of scenarios can be reset in one batched op."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
from torch import Tensor

from .world import Scenario


@dataclass
class ScenarioBank:
    """Scenario ``s`` of the bank is row ``s`` of each tensor; pedestrians padded to ``P`` slots."""

    names: list[str]
    start: Tensor  # [NS,3]
    goal: Tensor  # [NS,2]
    time_limit: Tensor  # [NS]
    ped_mask: Tensor  # [NS,P] bool
    ped_start: Tensor  # [NS,P,2]
    ped_waypoints: Tensor  # [NS,P,W,2]
    ped_n_waypoints: Tensor  # [NS,P] long (>= 1 for real slots)
    ped_cyclic: Tensor  # [NS,P] bool
    ped_speed: Tensor  # [NS,P]
    ped_radius: Tensor  # [NS,P]
    ped_static: Tensor  # [NS,P] bool
    ped_delay: Tensor  # [NS,P]
    ped_group: Tensor  # [NS,P] long, -1 = none
    # randomisation ranges, per scenario
    start_jitter: Tensor  # [NS]
    start_yaw_jitter: Tensor
    goal_jitter: Tensor
    ped_jitter: Tensor
    speed_lo: Tensor
    speed_hi: Tensor
    delay_jitter: Tensor

    @property
    def num_people(self) -> int:
        return self.ped_mask.shape[1]

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no scenario {name!r} in the bank (known: {', '.join(self.names)})") from None

    @classmethod
    def from_scenarios(cls, scenarios: Sequence[Scenario], device: torch.device | str = "cpu",
                       max_people: int = 0, dtype: torch.dtype = torch.float32) -> ScenarioBank:
        if not scenarios:
            raise ValueError("a scenario bank needs at least one scenario")
        most = max(len(s.pedestrians) for s in scenarios)
        p = max(most, max_people)
        if max_people and most > max_people:
            raise ValueError(f"sim.people.max_people={max_people} but a scenario has {most} pedestrians")
        w = max([1] + [len(ped.waypoints) for s in scenarios for ped in s.pedestrians])
        ns = len(scenarios)
        f = dict(dtype=dtype, device=device)
        z = lambda *shape: torch.zeros(*shape, **f)  # noqa: E731
        bank = cls(
            names=[s.name for s in scenarios],
            start=torch.tensor([s.start for s in scenarios], **f),
            goal=torch.tensor([s.goal for s in scenarios], **f),
            time_limit=torch.tensor([s.time_limit for s in scenarios], **f),
            ped_mask=torch.zeros(ns, p, dtype=torch.bool, device=device),
            ped_start=z(ns, p, 2),
            ped_waypoints=z(ns, p, w, 2),
            ped_n_waypoints=torch.ones(ns, p, dtype=torch.long, device=device),
            ped_cyclic=torch.zeros(ns, p, dtype=torch.bool, device=device),
            ped_speed=z(ns, p),
            ped_radius=torch.full((ns, p), 0.35, **f),
            ped_static=torch.zeros(ns, p, dtype=torch.bool, device=device),
            ped_delay=z(ns, p),
            ped_group=torch.full((ns, p), -1, dtype=torch.long, device=device),
            start_jitter=torch.tensor([s.randomisation.start_jitter for s in scenarios], **f),
            start_yaw_jitter=torch.tensor([s.randomisation.start_yaw_jitter for s in scenarios], **f),
            goal_jitter=torch.tensor([s.randomisation.goal_jitter for s in scenarios], **f),
            ped_jitter=torch.tensor([s.randomisation.ped_jitter for s in scenarios], **f),
            speed_lo=torch.tensor([s.randomisation.speed_scale[0] for s in scenarios], **f),
            speed_hi=torch.tensor([s.randomisation.speed_scale[1] for s in scenarios], **f),
            delay_jitter=torch.tensor([s.randomisation.delay_jitter for s in scenarios], **f),
        )
        # filling the padded tables is set-up work, done once per bank
        for si, s in enumerate(scenarios):
            for pi, ped in enumerate(s.pedestrians):
                bank.ped_mask[si, pi] = True
                bank.ped_start[si, pi] = torch.tensor(ped.start)
                wps = list(ped.waypoints) or [ped.start]
                bank.ped_waypoints[si, pi, : len(wps)] = torch.tensor(wps)
                bank.ped_waypoints[si, pi, len(wps):] = torch.tensor(wps[-1])
                bank.ped_n_waypoints[si, pi] = len(wps)
                bank.ped_cyclic[si, pi] = ped.cyclic
                bank.ped_speed[si, pi] = ped.speed
                bank.ped_radius[si, pi] = ped.radius
                bank.ped_static[si, pi] = ped.behaviour == "static"
                bank.ped_delay[si, pi] = ped.delay
                bank.ped_group[si, pi] = -1 if ped.group is None else ped.group
        return bank
