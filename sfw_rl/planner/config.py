"""Structured configuration of the SFW planner (Hydra schema of the ``planner`` group).

Defaults are the paper's controller parameters and, where the paper is silent, the official planner
and nav2 configuration; docs/planner.md lists them and every departure. They live here only:
``conf/planner/sfw.yaml`` is empty (the SFW planner is the default) and ``conf/planner/dwa.yaml`` holds its
two differences (the name, the social weight 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, is_dataclass, replace

from sfw_rl.constants import SFW_WEIGHTS, WEIGHT_NAMES

PREDICTIONS = ("exact", "cheap")
COSTMAPS = ("laser", "static", "both")
OBSTACLE_MODES = ("sum", "mean", "nearest")
DTYPES = ("float32", "float64")
# Project-wide order of the five cost weights (and of the agent's action).
MAX_KERNEL_CELLS = 11  # inflation radius in costmap cells that the laser costmap supports
DEFAULT_WEIGHTS = SFW_WEIGHTS  # the paper's static SFW weights


@dataclass
class PlannerConfig:
    """SFW / DWA planner settings. Units: metres, seconds, radians."""

    name: str = "sfw"  # sfw | dwa (a label for logs; the behaviour comes from the weights)
    device: str = "cpu"
    dtype: str = "float32"  # float64 for reference comparisons
    rate_hz: float = 10.0  # control cycles per second (the command is held in between)

    # kinematics (paper table; min_rot_vel from the official config)
    v_max: float = 0.6
    v_min: float = 0.08  # slowest speed of the approach trajectory near the goal
    w_max: float = 1.5
    min_rot_vel: float = 0.52  # slowest turn rate of the approach trajectory
    max_trans_acc: float = 0.15  # acceleration limits of the rollout (official config)
    max_rot_acc: float = 0.52

    # candidate grid: n_v linear speeds in [0, v_max] x n_w turn rates in [-w_max, w_max], (0,0) dropped
    n_v: int = 5
    n_w: int = 9

    # rollout
    sim_time: float = 2.5
    sim_granularity: float = 0.25  # rollout step; the step count is round(sim_time / sim_granularity)
    prediction: str = "exact"  # exact: people predicted per candidate; cheap: once per row, shared
    predict_standing: bool = True  # standing / still-waiting people stay in place in the prediction

    # path following and goal handling
    wp_tolerance: float = 2.0
    xy_goal_tolerance: float = 0.2
    approach_distance: float = 1.5  # within it the approach trajectory is tried first

    # robot and people
    robot_radius: float = 0.4
    people_radius: float = 0.35
    naive_goal_time: float = 1.0  # a person's goal is guessed as p + naive_goal_time * v
    people_velocity: float = 0.5  # desired speed of predicted people
    perception_range: float = 5.0  # people farther than this from the robot are not seen

    # laser points as the robot's SFM obstacles
    laser_range: float = 3.0  # hits farther than this are dropped
    laser_stride: int = 5  # every k-th beam (1 = all 360): 5x less work, 99% same decisions (docs/planner.md)
    filter_people_points: bool = True  # drop hits within people_radius of a perceived person

    # collision geometry (sfw_rl.sim.collision), shared with the simulator: a rollout state is rejected when
    # the robot is within the simulator's margin plus safety_margin of a person or a wall
    person_margin: float = 0.02  # = sim.person_margin (the env copies it)
    wall_margin: float = 0.0  # = sim.wall_margin (the env copies it)
    safety_margin: float = 0.05  # extra gap the planner keeps on top of the simulator's margins

    # Nav2-style costmap: laser (obstacle layer marked from the scan + inflation, rolling window; the
    # paper's nav2 config), static (inflated world distance field) or both (the larger cost)
    costmap: str = "laser"
    costmap_size: float = 5.0  # rolling window side, metres
    costmap_resolution: float = 0.05
    obstacle_max_range: float = 2.5  # hits farther than this do not mark
    inflation_radius: float = 0.55
    cost_scaling: float = 3.0
    inscribed_radius: float | None = None  # None = robot_radius

    # nav2 progress checker and recovery around the controller (sfw_rl.planner.recovery)
    recovery: bool = True
    progress_distance: float = 0.5  # the robot must move this far ...
    progress_time: float = 10.0  # ... within this long, else the controller fails
    recovery_wait: float = 5.0  # recovery: cancel (stop), wait, clear costmaps, retry
    max_recoveries: int = 6  # retries before navigation fails (the robot then stays stopped: a timeout)
    # give way (not in the paper's stack; off by default): before its wait, a recovery pulls the robot over
    # to its right (turn give_way_turn rad, drive at give_way_speed until the scan shows give_way_clearance
    # m to its right or anywhere ahead, or give_way_distance m driven, turn back), so a person met head-on in a
    # passage too narrow to pass a centred robot can squeeze by; docs/planner.md "Head-on in a narrow passage"
    give_way: bool = False
    give_way_turn: float = 0.7
    give_way_turn_rate: float = 1.0  # rad/s while turning (below w_max: the base's deceleration overshoots less)
    give_way_speed: float = 0.15
    give_way_clearance: float = 0.1
    give_way_distance: float = 1.0

    # SFM used for the social work and the prediction (the reference read these and never applied them)
    obstacle_mode: str = "mean"  # over laser points: sum | mean | nearest
    sfm_goal_weight: float = 2.0
    sfm_obstacle_weight: float = 10.0
    sfm_people_weight: float = 2.1

    # cost weights [distance, heading, velocity, costmap, social]
    weights: list[float] = field(default_factory=lambda: list(DEFAULT_WEIGHTS))
    tie_eps: float = 1e-5  # totals within this of the best count as tied (then higher v, lower |w|)
    compile: bool = False  # torch.compile the rollout step (slow first call; see docs/planner.md)
    # a batch of at least 2 x group_rows rows is planned in groups of at least group_rows rows of similar
    # people and laser-point counts, so a group pads its rows only to its own largest counts (same choices;
    # docs/planner.md "Performance"); 0 = always one group
    group_rows: int = 256

    @property
    def steps(self) -> int:
        """Rollout steps T."""
        return rollout_steps(self)

    def validate(self) -> None:
        """Refuse settings that would silently break the planner; the message names the field."""
        validate_planner_config(self)


def with_sim_margins(cfg, sim_cfg):
    """``cfg`` with the simulator's collision margins (``person_margin``, ``wall_margin``), so the planner's
    hit test uses the simulator's collision geometry (plus its own ``safety_margin``). A dataclass is
    copied; another config node is changed in place."""
    values = dict(person_margin=float(sim_cfg.person_margin), wall_margin=float(sim_cfg.wall_margin))
    if is_dataclass(cfg):
        return replace(cfg, **values)
    for k, v in values.items():
        setattr(cfg, k, v)
    return cfg


def rollout_steps(cfg) -> int:
    """Rollout steps T = round(sim_time / sim_granularity), at least 1 (works on OmegaConf nodes too)."""
    return max(1, int(round(cfg.sim_time / cfg.sim_granularity)))


def inscribed_radius(cfg) -> float:
    """The costmap's inscribed radius: ``inscribed_radius`` or, when null, the robot radius."""
    return float(cfg.robot_radius if cfg.inscribed_radius is None else cfg.inscribed_radius)


def _fail(name: str, msg: str) -> ValueError:
    return ValueError(f"planner.{name}: {msg}")


def validate_planner_config(cfg) -> None:
    """Checks of :class:`PlannerConfig` (also accepts an OmegaConf node with the same keys)."""
    positive = ("rate_hz", "v_max", "w_max", "max_trans_acc", "max_rot_acc", "sim_time", "sim_granularity",
                "wp_tolerance", "approach_distance", "robot_radius", "people_radius", "people_velocity",
                "perception_range", "laser_range", "cost_scaling", "costmap_size", "costmap_resolution",
                "obstacle_max_range", "progress_distance", "progress_time", "give_way_speed", "give_way_turn_rate",
                "give_way_clearance", "give_way_distance")
    for name in positive:
        v = getattr(cfg, name)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise _fail(name, f"must be > 0, got {v!r}")
    nonneg = ("v_min", "min_rot_vel", "xy_goal_tolerance", "naive_goal_time", "inflation_radius", "tie_eps",
              "sfm_goal_weight", "sfm_obstacle_weight", "sfm_people_weight", "person_margin", "safety_margin",
              "recovery_wait")
    for name in nonneg:
        v = getattr(cfg, name)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
            raise _fail(name, f"must be >= 0, got {v!r}")
    if not (isinstance(cfg.give_way_turn, (int, float)) and 0 < cfg.give_way_turn < math.pi):
        raise _fail("give_way_turn", f"must be in (0, pi) rad, got {cfg.give_way_turn!r}")
    if cfg.v_min > cfg.v_max:
        raise _fail("v_min", f"must be <= planner.v_max={cfg.v_max}, got {cfg.v_min}")
    if cfg.min_rot_vel > cfg.w_max:
        raise _fail("min_rot_vel", f"must be <= planner.w_max={cfg.w_max}, got {cfg.min_rot_vel}")
    if cfg.n_v < 2:
        raise _fail("n_v", f"must be >= 2 (0 and v_max), got {cfg.n_v}")
    if cfg.n_w < 1 or cfg.n_w % 2 == 0:
        raise _fail("n_w", f"must be odd and >= 1 (symmetric around 0), got {cfg.n_w}")
    if cfg.laser_stride < 1:
        raise _fail("laser_stride", f"must be >= 1, got {cfg.laser_stride}")
    if not (isinstance(cfg.group_rows, int) and cfg.group_rows >= 0):
        raise _fail("group_rows", f"must be an integer >= 0 (0: one group), got {cfg.group_rows!r}")
    if cfg.costmap not in COSTMAPS:
        raise _fail("costmap", f"expected one of {COSTMAPS}, got {cfg.costmap!r}")
    if cfg.max_recoveries < 0:
        raise _fail("max_recoveries", f"must be >= 0, got {cfg.max_recoveries}")
    if not math.isfinite(cfg.wall_margin):
        raise _fail("wall_margin", f"must be finite, got {cfg.wall_margin!r}")
    if cfg.prediction not in PREDICTIONS:
        raise _fail("prediction", f"expected one of {PREDICTIONS}, got {cfg.prediction!r}")
    if cfg.obstacle_mode not in OBSTACLE_MODES:
        raise _fail("obstacle_mode", f"expected one of {OBSTACLE_MODES}, got {cfg.obstacle_mode!r}")
    if cfg.dtype not in DTYPES:
        raise _fail("dtype", f"expected one of {DTYPES}, got {cfg.dtype!r}")
    inscribed = inscribed_radius(cfg)
    if not (math.isfinite(inscribed) and inscribed > 0):
        raise _fail("inscribed_radius", f"must be > 0 (or null: robot_radius), got {cfg.inscribed_radius!r}")
    if cfg.inflation_radius < inscribed:
        raise _fail("inflation_radius",
                    f"must be >= the inscribed radius {inscribed}, got {cfg.inflation_radius}")
    kernel = math.ceil(cfg.inflation_radius / cfg.costmap_resolution - 1e-9)
    # the laser costmap's uint8 distance transform holds squared offsets up to MAX_KERNEL_CELLS**2
    if cfg.costmap != "static" and kernel > MAX_KERNEL_CELLS:
        raise _fail("inflation_radius",
                    f"inflation_radius / costmap_resolution must be <= {MAX_KERNEL_CELLS} cells, got "
                    f"{cfg.inflation_radius} / {cfg.costmap_resolution} = {kernel}")
    w = list(cfg.weights)
    if len(w) != len(WEIGHT_NAMES) or not all(isinstance(x, (int, float)) and math.isfinite(x) and x >= 0
                                              for x in w):
        raise _fail("weights", f"expected 5 finite numbers >= 0 {list(WEIGHT_NAMES)}, got {w!r}")
