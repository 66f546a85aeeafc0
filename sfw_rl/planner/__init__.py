"""The Social Force Window planner (batched) and its DWA baseline (social weight 0)."""

from .config import DEFAULT_WEIGHTS, WEIGHT_NAMES, PlannerConfig
from .perception import PlannerInput, perceive
from .sfw import APPROACH, AT_GOAL, BLOCKED, GRID, PlannerOutput, SFWPlanner, candidate_grid

__all__ = [
    "APPROACH", "AT_GOAL", "BLOCKED", "DEFAULT_WEIGHTS", "GRID", "PlannerConfig",
    "PlannerInput", "PlannerOutput", "SFWPlanner", "WEIGHT_NAMES", "candidate_grid", "perceive",
]
