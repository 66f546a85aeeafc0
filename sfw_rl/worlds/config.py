"""Schemas of the ``scenario`` config group: which scenario set a run uses and the generator's ranges.

Kept apart from the generator (``generator.py``) so that the apps' schemas (``sfw_rl/config.py``) and the
generator share one definition without the schema module pulling in the generator's geometry.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from omegaconf import MISSING

from .crowd import CrowdConfig

PATTERNS = ("passing", "overtaking", "crossing", "standing")


@dataclass
class PatternWeights:
    """Relative frequency of each way a generated person meets the robot."""

    passing: float = 1.0  # walks the robot's path backwards, from ahead of it
    overtaking: float = 1.0  # walks the path forwards ahead of the robot, slower than it
    crossing: float = 1.0  # crosses the path ahead, perpendicular to it, where there is room on both sides
    standing: float = 0.5  # stands still on or next to the path


@dataclass
class GeneratedRandomisation:
    """Per-reset ranges the generator writes into every scenario it makes (the same keys as a world file's
    ``randomisation``, which :class:`sfw_rl.sim.world.Randomisation` reads; these are the generator's defaults)."""

    start_jitter: float = 0.15
    start_yaw_jitter: float = 0.1
    goal_jitter: float = 0.15
    ped_jitter: float = 0.1  # more would move turning points into the walls' push (see turn_clearance)
    speed_scale: list[float] = field(default_factory=lambda: [0.9, 1.1])  # narrow, or slow walkers stall
    delay_jitter: float = 1.0


@dataclass
class GeneratorConfig:
    """Ranges of :class:`ScenarioGenerator` (Hydra schema of ``scenario.generator``)."""

    min_people: int = 0
    max_people: int = 8
    patterns: PatternWeights = field(default_factory=PatternWeights)
    group_probability: float = 0.25  # chance that a person comes with a companion at their side (same group)
    min_path_length: float = 4.0  # metres of global path between start and goal
    max_path_length: float = 12.0
    node_spacing: float = 0.5  # roadmap grid over the free space; starts and goals are drawn near its nodes
    node_clearance: float = 0.6  # wall clearance of starts, goals, roadmap nodes and edges
    # grid of the generator's A*: coarser than the simulator's 0.1 m (4x faster), and every path it finds
    # exists on the finer grid too, since a free coarse cell is made of free fine cells
    planner_resolution: float = 0.2
    start_yaw_offset: float = 0.5  # start heading = path direction + U(-x, x) radians
    walk_speed: list[float] = field(default_factory=lambda: [0.45, 0.75])  # passing and crossing people, m/s
    # people the robot overtakes, m/s; much slower SFM walkers stall at corners and doors (their goal
    # force loses to the walls' push)
    slow_speed: list[float] = field(default_factory=lambda: [0.28, 0.36])
    lateral_offset: float = 0.4  # walkers keep U(-x, x) metres beside the path, so either side gets used
    standing_offset: float = 0.6  # standing people stand U(-x, x) metres beside the path
    overtake_gap: list[float] = field(default_factory=lambda: [1.2, 3.0])  # head start along the path, metres
    crossing_min_extent: float = 1.0  # free room needed on both sides of the path where someone crosses
    crossing_max_extent: float = 4.0  # how far from the path a crossing starts and ends at most
    pass_gap: float = 1.0  # free width the robot needs past standing people, between them and walls
    robot_speed: float = 0.45  # nominal robot speed along its path, to time encounters
    robot_start_delay: float = 1.0  # seconds the robot needs to get going
    ped_radius: float = 0.35
    ped_clearance: float = 0.35  # wall clearance of people's starts and of the legs they walk
    # wall clearance of the points where walkers turn: the simulator moves a walker on once it is within
    # 0.3 m of its waypoint, and walls hold an SFM walker 0.6-0.9 m off, so a tighter turn is never reached
    turn_clearance: float = 0.75
    time_limit_base: float = 20.0  # time limit = base + path length / time_limit_speed, capped at max
    time_limit_speed: float = 0.25
    time_limit_max: float = 90.0
    holdout: list[str] = field(default_factory=lambda: [f"ep{i:02d}" for i in range(1, 7)])
    holdout_tolerance: float = 1.0  # no start within this of a held-out start while the goal is near its goal
    max_attempts: int = 200  # start/goal draws per scenario before giving up
    randomisation: GeneratedRandomisation = field(default_factory=GeneratedRandomisation)

    def validate(self) -> None:
        """Refuse ranges that would make the generator loop or produce impossible people, with the key's name."""

        def fail(key: str, msg: str) -> ValueError:
            return ValueError(f"scenario.generator.{key}: {msg}")

        if not 0 <= self.min_people <= self.max_people:
            raise fail("min_people", f"expected 0 <= min_people <= max_people, got {self.min_people}, "
                                     f"{self.max_people}")
        if not 0 < self.min_path_length < self.max_path_length:
            raise fail("min_path_length", "expected 0 < min_path_length < max_path_length")
        weights = [getattr(self.patterns, p) for p in PATTERNS]
        if min(weights) < 0 or (self.max_people > 0 and sum(weights) <= 0):
            raise fail("patterns", f"weights must be >= 0 and not all zero, got {weights}")
        for key in ("walk_speed", "slow_speed", "overtake_gap"):
            lo, hi = getattr(self, key)
            if not 0 < lo <= hi:
                raise fail(key, f"expected 0 < low <= high, got {[lo, hi]}")
        if self.slow_speed[1] >= self.robot_speed:
            raise fail("slow_speed", f"overtaken people must be slower than robot_speed={self.robot_speed}")
        if not 0 <= self.group_probability <= 1:
            raise fail("group_probability", f"expected a probability, got {self.group_probability}")
        if self.node_spacing <= 0 or self.node_clearance <= 0:
            raise fail("node_spacing", "node_spacing and node_clearance must be > 0")
        if self.time_limit_speed <= 0 or self.time_limit_max <= 0:
            raise fail("time_limit_speed", "time_limit_speed and time_limit_max must be > 0")
        lo, hi = self.randomisation.speed_scale
        if not 0 < lo <= hi:
            raise fail("randomisation.speed_scale", f"expected 0 < low <= high, got {[lo, hi]}")


@dataclass
class EpisodeRef:
    """One named scenario of one world."""

    world: str = MISSING
    scenario: str = MISSING


@dataclass
class ScenarioConfig:
    """Hydra group ``scenario``: the scenario set a run trains or evaluates on.

    ``source: generator`` draws ``num_scenarios`` scenarios in ``world`` with ``generator`` (plus the world's
    hand-made scenarios that are not held out, when ``include_world_scenarios``); ``source: named`` uses the
    ``episodes`` listed, or every scenario of ``world`` when the list is empty; ``source: crowd`` draws
    ``num_scenarios`` circle- or square-crossing scenarios (``crowd``, :mod:`sfw_rl.worlds.crowd`) in ``world``.
    """

    source: str = "generator"
    world: str = "paper_train"
    episodes: list[EpisodeRef] = field(default_factory=list)
    num_scenarios: int = 1000
    seed: int = 0
    include_world_scenarios: bool = True
    generator: GeneratorConfig = field(default_factory=GeneratorConfig)
    crowd: CrowdConfig = field(default_factory=CrowdConfig)
