"""Colours and event severities shared by the MCAP and Rerun recorders.

Both viewers should tell the same story at a glance (same colour for the robot, people, walls and the
same cost colour ramp for candidate trajectories), so the choices live here once.
"""

from __future__ import annotations

import numpy as np

# RGBA in [0, 1]
ROBOT = (0.12, 0.47, 0.95, 0.8)
PEOPLE = (0.95, 0.55, 0.1, 0.8)
WALLS = (0.2, 0.2, 0.2, 1.0)
GLOBAL_PATH = (0.1, 0.7, 0.3, 0.8)
GOAL = (0.1, 0.8, 0.2, 1.0)
WAYPOINT = (0.6, 0.2, 0.9, 1.0)
LIDAR = (0.9, 0.1, 0.1, 0.9)
REJECTED = (0.5, 0.5, 0.5, 0.25)

_RAMP_LOW = np.array([0.1, 0.8, 0.2, 0.9])  # cheapest candidate: green
_RAMP_HIGH = np.array([0.9, 0.15, 0.1, 0.9])  # most expensive accepted candidate: red


def cost_colors(costs: np.ndarray) -> np.ndarray:
    """RGBA [..., C, 4] for candidate costs [..., C]: green (cheapest) to red per step, grey if rejected.

    Costs are normalised within each step because only the ranking matters to the planner: the
    absolute scale of J changes with the weights the agent picks.
    """
    costs = np.asarray(costs, dtype=np.float64)
    finite = np.isfinite(costs)
    lo = np.where(finite, costs, np.inf).min(axis=-1, keepdims=True)
    hi = np.where(finite, costs, -np.inf).max(axis=-1, keepdims=True)
    span = np.where(hi > lo, hi - lo, 1.0)
    with np.errstate(invalid="ignore"):  # inf - inf on all-rejected steps; replaced by grey below
        s = np.clip((costs - lo) / span, 0.0, 1.0)
    ramp = (1.0 - s[..., None]) * _RAMP_LOW + s[..., None] * _RAMP_HIGH
    return np.where(finite[..., None], ramp, np.asarray(REJECTED))


def event_level(text: str) -> str:
    """Severity of an episode event from its text: collisions are errors, timeouts warnings."""
    low = text.lower()
    if "collision" in low or "collided" in low:
        return "error"
    if "timeout" in low or "time limit" in low or "stuck" in low:
        return "warning"
    return "info"
