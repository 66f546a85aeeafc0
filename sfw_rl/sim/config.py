"""Structured configuration of the simulator (Hydra schema and plain-Python defaults in one place)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

ROBOT_MODES = ("obstacle", "agent", "both", "ignore")


@dataclass
class RobotConfig:
    radius: float = 0.4
    v_max: float = 0.6  # m/s
    w_max: float = 1.5  # rad/s
    acc_v: float = 1.0  # m/s^2 of the base controller (the planner assumes its own, lower, limits)
    acc_w: float = 3.0  # rad/s^2


@dataclass
class LidarConfig:
    beams: int = 360
    max_range: float = 3.0
    noise_std: float = 0.0  # Gaussian range noise, metres
    sectors: int = 36  # min-pooled view for the agent


@dataclass
class PeopleConfig:
    robot_mode: str = "obstacle"  # how pedestrians treat the robot: obstacle | agent | both | ignore
    robot_evasion: float = 0.0  # obstacle mode: sideways part of the robot's repulsion, x its strength
    robot_clearance: float = 0.0  # obstacle mode: the gap people keep to the robot, added to their radius
    social_weight: float = 2.1  # A of the pedestrians' own SFM (HuNavSim uses 5.0)
    obstacle_mode: str = "sum"  # sum | mean over wall points (+ the robot), or the nearest one of them
    goal_radius: float = 0.3  # a waypoint counts as reached within this distance
    max_people: int = 0  # pedestrian slots per row; 0 = the most any scenario of the world has


@dataclass
class PathConfig:
    resolution: float = 0.1  # global-planner grid, metres
    clearance_weight: float = 2.0  # Nav2-like soft cost near walls keeps the path off them
    clearance_scale: float = 3.0  # 1/m decay of that cost


@dataclass
class SimConfig:
    """Simulator settings. ``dt`` is the physics step; the planner and agent run at multiples of it."""

    device: str = "cpu"
    dt: float = 0.1
    seed: int = 0
    goal_tolerance: float = 0.3
    wall_margin: float = 0.0  # robot-wall collision when clearance - radius < margin
    person_margin: float = 0.02  # robot-person collision when distance - radii < margin
    map_resolution: float = 0.05  # distance field / costmap grid
    robot: RobotConfig = field(default_factory=RobotConfig)
    lidar: LidarConfig = field(default_factory=LidarConfig)
    people: PeopleConfig = field(default_factory=PeopleConfig)
    path: PathConfig = field(default_factory=PathConfig)

    def validate(self) -> None:
        """Refuse settings that would silently break the physics (called by the simulator)."""
        # "not x > 0" rather than "x <= 0": a NaN fails every comparison and must be refused too
        for name in ("dt", "goal_tolerance", "map_resolution"):
            if not 0 < getattr(self, name) < math.inf:
                raise ValueError(f"sim.{name}: must be > 0 and finite, got {getattr(self, name)}")
        if self.lidar.beams < 1 or self.lidar.sectors < 1:
            raise ValueError(f"sim.lidar.beams / sim.lidar.sectors: must be >= 1, got {self.lidar.beams} / "
                             f"{self.lidar.sectors}")
        if self.people.robot_mode not in ROBOT_MODES:
            raise ValueError(f"sim.people.robot_mode: expected one of {ROBOT_MODES}, got {self.people.robot_mode!r}")
        if self.lidar.beams % self.lidar.sectors:
            raise ValueError(
                f"sim.lidar.sectors: {self.lidar.sectors} must divide sim.lidar.beams={self.lidar.beams}"
            )
        if not self.people.robot_clearance >= 0 or not abs(self.people.robot_evasion) < float("inf"):
            raise ValueError("sim.people: robot_clearance must be >= 0 and robot_evasion finite, got "
                             f"{self.people.robot_clearance!r}, {self.people.robot_evasion!r}")
        for name in ("radius", "v_max", "w_max", "acc_v", "acc_w"):
            if not 0 < getattr(self.robot, name) < math.inf:
                raise ValueError(f"sim.robot.{name}: must be > 0 and finite, got {getattr(self.robot, name)}")
        if not 0 < self.lidar.max_range < math.inf or not self.lidar.noise_std >= 0:
            raise ValueError(f"sim.lidar: max_range must be > 0 and noise_std >= 0, got {self.lidar.max_range} / "
                             f"{self.lidar.noise_std}")
