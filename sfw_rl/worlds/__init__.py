"""The paper's two worlds and twelve test episodes (``worlds/paper_*.yaml``), a generator of training
scenarios for the first world, the ``scenario`` config group's schema, and PNG rendering.

``python -m sfw_rl.worlds --help`` lists, renders and checks them; ``docs/worlds.md`` describes them.
"""

from .config import EpisodeRef, GeneratedRandomisation, GeneratorConfig, PatternWeights, ScenarioConfig
from .crowd import CrowdConfig, CrowdGenerator
from .generator import (
    PAPER_EPISODES,
    ScenarioGenerator,
    holdout_conflict,
    resolve_scenarios,
    scenario_config,
    validate_scenario,
)

__all__ = [
    "CrowdConfig",
    "CrowdGenerator",
    "PAPER_EPISODES",
    "EpisodeRef",
    "GeneratorConfig",
    "PatternWeights",
    "GeneratedRandomisation",
    "ScenarioConfig",
    "ScenarioGenerator",
    "holdout_conflict",
    "resolve_scenarios",
    "scenario_config",
    "validate_scenario",
]
