"""The crowd-navigation field's standard benchmark settings, as a scenario family: circle crossing and
square crossing (CrowdNav, Chen et al. 2019, and the papers that report on it).

- **circle crossing**: ``people`` people start on a circle of ``radius`` (uniform angle, each coordinate
  moved by up to ``noise``) and walk to the antipodal point of their start; the robot crosses the circle
  from ``(0, -radius)`` to ``(0, radius)``, relative to the middle of the world's bounds.
- **square crossing**: each person starts at a random point of one half of a ``width`` x ``height`` square
  (west or east, at random) and walks to a random point of the other half; same robot.

As in CrowdNav, a person is redrawn while they would start or end within ``2 * ped_radius +
discomfort`` of another person's start or end, or within ``robot radius + ped_radius + discomfort`` of
the robot's start or goal. Scenario ``i`` of ``sample(n, seed)`` depends only on ``(seed, i)``.
Differences from CrowdNav's numbers (its robot and people at 1 m/s, radius 0.3, ORCA people who do not see
the robot): here the robot is the paper's (v_max 0.6 m/s, radius 0.4), the people are the simulator's SFM
walkers at ``ped_speed`` who avoid each other and, by default, the robot (``sim.people.robot_mode``), and
they stop at their goals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from sfw_rl.sim.world import DEFAULT_ROBOT_RADIUS, PedestrianSpec, Randomisation, Scenario, World

CROWD_PATTERNS = ("circle", "square")


@dataclass
class CrowdConfig:
    """Schema of ``scenario.crowd`` (``source: crowd``)."""

    pattern: str = "circle"  # circle | square
    people: int = 5
    radius: float = 4.0  # circle crossing: circle radius, m (the robot's route is its diameter)
    width: float = 10.0  # square crossing: square size, m, centred on the middle of the world's bounds
    height: float = 10.0
    noise: float = 0.5  # circle crossing: each start coordinate moves by up to this, m
    ped_speed: float = 0.6  # desired speed of every person, m/s
    ped_radius: float = 0.3  # CrowdNav's
    discomfort: float = 0.2  # extra spacing of starts and goals, m
    time_limit: float = 60.0
    # resampled at every reset (world-format randomisation): runs of one scenario differ by this much
    start_jitter: float = 0.0
    ped_jitter: float = 0.1
    speed_scale: list[float] = field(default_factory=lambda: [0.9, 1.1])
    delay_jitter: float = 0.0
    max_attempts: int = 1000  # draws per person before giving up

    def validate(self) -> None:
        def fail(key: str, msg: str) -> ValueError:
            return ValueError(f"scenario.crowd.{key}: {msg}")

        if self.pattern not in CROWD_PATTERNS:
            raise fail("pattern", f"expected one of {', '.join(CROWD_PATTERNS)}, got {self.pattern!r}")
        if self.people < 0:
            raise fail("people", f"must be >= 0, got {self.people}")
        for key in ("radius", "width", "height", "ped_speed", "ped_radius", "time_limit"):
            if not getattr(self, key) > 0:
                raise fail(key, f"must be > 0, got {getattr(self, key)}")
        for key in ("noise", "discomfort", "start_jitter", "ped_jitter", "delay_jitter"):
            if getattr(self, key) < 0:
                raise fail(key, f"must be >= 0, got {getattr(self, key)}")
        lo, hi = self.speed_scale
        if not 0 < lo <= hi:
            raise fail("speed_scale", f"expected 0 < low <= high, got {[lo, hi]}")


class CrowdGenerator:
    """Circle- or square-crossing scenarios in an open ``world`` (``worlds/crowd.yaml``), centred on the middle
    of its bounds (the origin there), so any open layout of a user's can host them; every person's start, goal
    and straight walk must lie in the world's free space."""

    def __init__(self, world: World, cfg: CrowdConfig | None = None, robot_radius: float = DEFAULT_ROBOT_RADIUS):
        self.world = world
        self.cfg = cfg or CrowdConfig()
        self.cfg.validate()
        self.robot_radius = robot_radius
        c = self.cfg
        x0, y0, x1, y1 = world.bounds
        self.centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
        half = np.array([0.0, c.radius if c.pattern == "circle" else c.height / 2])
        self.start, self.goal = self.centre - half, self.centre + half
        for what, xy in (("robot start", self.start), ("robot goal", self.goal)):
            if (not world.inside_bounds(xy, robot_radius) or world.inside_solid(xy)
                    or world.clearance(xy) <= robot_radius):
                raise ValueError(f"scenario.crowd: the {what} ({xy[0]:.2f}, {xy[1]:.2f}) is not in {world.name}'s "
                                 "free space (radius/height too large for the world?)")
        self.randomisation = Randomisation(start_jitter=c.start_jitter, goal_jitter=c.start_jitter,
                                           ped_jitter=c.ped_jitter, speed_scale=tuple(c.speed_scale),
                                           delay_jitter=c.delay_jitter)

    def sample(self, n: int, seed: int = 0) -> list[Scenario]:
        return [self.scenario(seed, i) for i in range(n)]

    def _draw(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        c = self.cfg
        if c.pattern == "circle":
            a = rng.uniform(0.0, 2.0 * math.pi)
            p = c.radius * np.array([math.cos(a), math.sin(a)]) + rng.uniform(-c.noise, c.noise, 2)
            return self.centre + p, self.centre - p
        sign = rng.choice((-1.0, 1.0))
        p = np.array([sign * rng.uniform(0.0, c.width / 2), rng.uniform(-c.height / 2, c.height / 2)])
        g = np.array([-sign * rng.uniform(0.0, c.width / 2), rng.uniform(-c.height / 2, c.height / 2)])
        return self.centre + p, self.centre + g

    def scenario(self, seed: int, i: int) -> Scenario:
        """Scenario ``i`` of the draw ``seed``."""
        from .generator import pedestrian_problems

        c = self.cfg
        rng = np.random.default_rng([seed, i, 7])
        people: list[PedestrianSpec] = []
        ends: list[np.ndarray] = []
        person_gap = 2 * c.ped_radius + c.discomfort
        robot_gap = self.robot_radius + c.ped_radius + c.discomfort
        for k in range(c.people):
            for _ in range(c.max_attempts):
                p, g = self._draw(rng)
                if np.linalg.norm(p - g) < 1e-3:
                    continue
                if min(np.linalg.norm(p - q) for q in (self.start, self.goal)) < robot_gap:
                    continue
                if min(np.linalg.norm(g - q) for q in (self.start, self.goal)) < max(robot_gap, 1.0):
                    continue  # nobody stops on the robot's goal
                if any(min(np.linalg.norm(p - e), np.linalg.norm(g - e)) < person_gap for e in ends):
                    continue
                ped = PedestrianSpec(start=(round(float(p[0]), 3), round(float(p[1]), 3)),
                                     waypoints=((round(float(g[0]), 3), round(float(g[1]), 3)),), cyclic=False,
                                     speed=c.ped_speed, radius=c.ped_radius)
                if pedestrian_problems(self.world, ped, self.start, self.goal, self.robot_radius,
                                       c.ped_radius):
                    continue
                people.append(ped)
                ends += [p, g]
                break
            else:
                raise ValueError(f"scenario.crowd: no room for person {k + 1} of {c.people} in scenario {i} "
                                 f"(seed {seed}); fewer people or a larger radius/width")
        what = (f"circle crossing, radius {c.radius:g} m" if c.pattern == "circle"
                else f"square crossing, {c.width:g} x {c.height:g} m")
        return Scenario(
            name=f"{c.pattern}_{i:03d}",
            description=f"Crowd benchmark: {what}, {c.people} people at {c.ped_speed:g} m/s (seed {seed}).",
            start=(float(self.start[0]), float(self.start[1]), math.pi / 2),
            goal=(float(self.goal[0]), float(self.goal[1])),
            pedestrians=tuple(people),
            randomisation=self.randomisation,
            time_limit=c.time_limit,
        )
