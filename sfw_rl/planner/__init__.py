"""The Social Force Window planner (batched), its DWA baseline (social weight 0) and closed-loop driving."""

from .closed_loop import DriveResult, drive
from .config import DEFAULT_WEIGHTS, WEIGHT_NAMES, PlannerConfig
from .perception import PlannerInput, perceive
from .sfw import APPROACH, AT_GOAL, BLOCKED, GRID, PlannerOutput, SFWPlanner, candidate_grid

__all__ = [
    "APPROACH", "AT_GOAL", "BLOCKED", "DEFAULT_WEIGHTS", "GRID", "DriveResult", "PlannerConfig",
    "PlannerInput", "PlannerOutput", "SFWPlanner", "WEIGHT_NAMES", "candidate_grid", "drive", "perceive",
]
