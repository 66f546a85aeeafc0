"""The one collision geometry of the project: robot and people are discs, walls are the world's segments.

The simulator's collision flags (``Simulator.step``) and the planner's rollout hit test
(``SFWPlanner``) both call these functions; the planner adds its ``safety_margin`` on top of the
simulator's margins, so a rollout it accepts is never one the simulator would score as a collision
(docs/planner.md, "Collision geometry").
"""

from __future__ import annotations

import torch
from torch import Tensor


def person_contact(x: Tensor, y: Tensor, px: Tensor, py: Tensor, robot_radius: float, person_radius: Tensor,
                   margin: float, mask: Tensor, people_first: bool = False) -> Tensor:
    """Robot at (x, y) [...] against people (px, py) [...,P] ([P, ...] with ``people_first``): True, in the
    people's layout, where the gap (centre distance minus both radii) is below ``margin`` and the person is
    valid (``mask``)."""
    d = 0 if people_first else -1
    dx, dy = x.unsqueeze(d) - px, y.unsqueeze(d) - py
    gap = torch.sqrt(dx * dx + dy * dy) - (robot_radius + person_radius)
    return (gap < margin) & mask


def wall_contact(clearance: Tensor, robot_radius: float, margin: float) -> Tensor:
    """True where the robot's centre clearance to the nearest wall, minus its radius, is below ``margin``."""
    return clearance - robot_radius < margin
