"""One recorded episode as plain numpy arrays: the common currency of simulator, evaluator and recorders.

The simulator and the evaluator produce an :class:`EpisodeRecord` (or, while an episode runs, one
:class:`StepRecord` per step for the streaming MCAP writer); the MCAP and Rerun recorders only ever see
these classes, so neither has to know about torch, batching or the planner's internals.

Every array is coerced to its documented dtype (float32 unless noted) and its shape is checked on
construction, because a wrongly shaped array would otherwise only show up as a garbled plot or a
broken file long after the run that wrote it. Shape errors are a ``ValueError`` that names the field.

Symbols used in shapes: T steps, P people slots, R lidar beams, C planner candidates, K points per
candidate trajectory, S wall segments, N global path poses.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

WEIGHT_NAMES = ("w_d", "w_h", "w_v", "w_o", "w_s")
"""Order of the SFW cost weights in ``weights`` (distance, heading, velocity, obstacle, social)."""

COST_NAMES = ("C_d", "C_h", "C_v", "C_o", "C_s")
"""Order of the SFW cost terms of the chosen trajectory in ``cost_terms``; J = sum(w * C)."""

_F32 = np.float32

# field -> (dtype, per-step shape); an EpisodeRecord stores them with a leading T axis.
_STEP_FIELDS: dict[str, tuple[type, tuple[int | str, ...]]] = {
    "t": (_F32, ()),
    "step": (np.int64, ()),
    "robot_pose": (_F32, (3,)),
    "robot_vel": (_F32, (2,)),
    "cmd": (_F32, (2,)),
    "people_pos": (_F32, ("P", 2)),
    "people_vel": (_F32, ("P", 2)),
    "people_mask": (np.bool_, ("P",)),
    "lidar_ranges": (_F32, ("R",)),
    "weights": (_F32, (len(WEIGHT_NAMES),)),
    "cost_terms": (_F32, (len(COST_NAMES),)),
    "candidates": (_F32, ("C", "K", 2)),
    "candidate_costs": (_F32, ("C",)),
    "waypoint": (_F32, (2,)),
}
_OPTIONAL = ("candidates", "candidate_costs", "waypoint")

# fields that do not change during an episode -> (dtype, shape)
_SCENE_FIELDS: dict[str, tuple[type, tuple[int | str, ...]]] = {
    "people_radius": (_F32, ("P",)),
    "walls": (_F32, ("S", 4)),
    "global_path": (_F32, ("N", 2)),
    "goal": (_F32, (2,)),
}
_SCENE_SCALARS = ("robot_radius", "lidar_angle_min", "lidar_angle_increment", "lidar_max_range")


class _Shapes:
    """Binds shape symbols (T, P, ...) to the first size seen and checks every later use against it."""

    def __init__(self, owner: str, **bound: int) -> None:
        self.owner = owner
        self.dims: dict[str, int] = dict(bound)

    def coerce(self, name: str, value: Any, dtype: type, shape: tuple[int | str, ...]) -> np.ndarray:
        arr = np.asarray(value, dtype=dtype)
        ok = arr.ndim == len(shape)
        if ok:
            for want, got in zip(shape, arr.shape, strict=True):
                if isinstance(want, str):
                    want = self.dims.setdefault(want, got)
                ok = ok and want == got
        if not ok:
            expected = ", ".join(f"{d}={self.dims[d]}" if d in self.dims else str(d) for d in shape)
            raise ValueError(f"{self.owner}.{name}: expected shape ({expected}), got {tuple(arr.shape)}")
        return arr


def _check_candidates(owner: str, candidates: Any, candidate_costs: Any) -> None:
    if (candidates is None) != (candidate_costs is None):
        raise ValueError(f"{owner}.candidates: candidates and candidate_costs must be given together")


@dataclass(kw_only=True)
class EpisodeScene:
    """The part of an episode that does not change per step; the streaming writer needs it up front."""

    people_radius: np.ndarray  # [P]
    walls: np.ndarray  # [S, 4] x0, y0, x1, y1
    global_path: np.ndarray  # [N, 2]
    goal: np.ndarray  # [2]
    robot_radius: float
    lidar_angle_min: float
    lidar_angle_increment: float
    lidar_max_range: float

    def __post_init__(self) -> None:
        shapes = _Shapes(type(self).__name__)
        for name, (dtype, shape) in _SCENE_FIELDS.items():
            setattr(self, name, shapes.coerce(name, getattr(self, name), dtype, shape))
        for name in _SCENE_SCALARS:
            setattr(self, name, float(getattr(self, name)))

    def to_json(self) -> dict[str, Any]:
        """Plain lists and floats, for the JSON attachment of an MCAP file."""
        out: dict[str, Any] = {name: getattr(self, name).tolist() for name in _SCENE_FIELDS}
        out.update({name: getattr(self, name) for name in _SCENE_SCALARS})
        return out


@dataclass(kw_only=True)
class StepRecord:
    """One simulation step: what the streaming MCAP writer receives while the episode runs."""

    t: float
    step: int
    robot_pose: np.ndarray  # [3] x, y, yaw
    robot_vel: np.ndarray  # [2] measured v, w
    cmd: np.ndarray  # [2] commanded v, w
    people_pos: np.ndarray  # [P, 2]
    people_vel: np.ndarray  # [P, 2]
    people_mask: np.ndarray  # [P] bool
    lidar_ranges: np.ndarray  # [R]
    weights: np.ndarray  # [5] in WEIGHT_NAMES order
    cost_terms: np.ndarray  # [5] in COST_NAMES order
    candidates: np.ndarray | None = None  # [C, K, 2]
    candidate_costs: np.ndarray | None = None  # [C], inf = rejected
    waypoint: np.ndarray | None = None  # [2]
    rewards: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        owner = type(self).__name__
        _check_candidates(owner, self.candidates, self.candidate_costs)
        shapes = _Shapes(owner)
        for name, (dtype, shape) in _STEP_FIELDS.items():
            value = getattr(self, name)
            if value is not None and shape:
                setattr(self, name, shapes.coerce(name, value, dtype, shape))
        self.t = float(self.t)
        self.step = int(self.step)
        self.rewards = {str(k): float(v) for k, v in self.rewards.items()}


@dataclass(kw_only=True)
class EpisodeRecord:
    """One whole episode; per-step arrays carry a leading T axis (see module docstring for symbols)."""

    t: np.ndarray  # [T] sim time, s
    step: np.ndarray  # [T] int64
    robot_pose: np.ndarray  # [T, 3] x, y, yaw
    robot_vel: np.ndarray  # [T, 2] measured v, w
    cmd: np.ndarray  # [T, 2] commanded v, w
    people_pos: np.ndarray  # [T, P, 2]
    people_vel: np.ndarray  # [T, P, 2]
    people_mask: np.ndarray  # [T, P] bool
    people_radius: np.ndarray  # [P]
    lidar_ranges: np.ndarray  # [T, R]
    lidar_angle_min: float
    lidar_angle_increment: float
    lidar_max_range: float
    weights: np.ndarray  # [T, 5] in WEIGHT_NAMES order
    cost_terms: np.ndarray  # [T, 5] in COST_NAMES order
    candidates: np.ndarray | None = None  # [T, C, K, 2]
    candidate_costs: np.ndarray | None = None  # [T, C], inf = rejected
    waypoint: np.ndarray | None = None  # [T, 2]
    rewards: dict[str, np.ndarray] = field(default_factory=dict)  # name -> [T]
    walls: np.ndarray  # [S, 4]
    global_path: np.ndarray  # [N, 2]
    goal: np.ndarray  # [2]
    robot_radius: float
    metrics: dict[str, float] = field(default_factory=dict)
    events: list[tuple[float, str]] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        owner = type(self).__name__
        _check_candidates(owner, self.candidates, self.candidate_costs)
        shapes = _Shapes(owner)
        for name, (dtype, shape) in _STEP_FIELDS.items():
            value = getattr(self, name)
            if value is not None:
                setattr(self, name, shapes.coerce(name, value, dtype, ("T", *shape)))
        for name, (dtype, shape) in _SCENE_FIELDS.items():
            setattr(self, name, shapes.coerce(name, getattr(self, name), dtype, shape))
        for name in _SCENE_SCALARS:
            setattr(self, name, float(getattr(self, name)))
        self.rewards = {
            str(k): shapes.coerce(f"rewards[{k!r}]", v, _F32, ("T",)) for k, v in self.rewards.items()
        }
        self.metrics = {str(k): float(v) for k, v in self.metrics.items()}
        self.events = [(float(t), str(text)) for t, text in self.events]

    @property
    def num_steps(self) -> int:
        return int(self.t.shape[0])

    def scene(self) -> EpisodeScene:
        return EpisodeScene(
            **{name: getattr(self, name) for name in _SCENE_FIELDS},
            **{name: getattr(self, name) for name in _SCENE_SCALARS},
        )

    def step_record(self, i: int) -> StepRecord:
        """Step ``i`` as the streaming writer would have received it."""
        arrays = {
            name: None if getattr(self, name) is None else getattr(self, name)[i] for name in _STEP_FIELDS
        }
        return StepRecord(**arrays, rewards={k: float(v[i]) for k, v in self.rewards.items()})

    @classmethod
    def from_steps(
        cls,
        scene: EpisodeScene,
        steps: list[StepRecord],
        *,
        metrics: dict[str, float] | None = None,
        events: list[tuple[float, str]] | None = None,
        meta: dict[str, Any] | None = None,
    ) -> EpisodeRecord:
        """Stack per-step records (as collected by a simulator loop or read back from a file)."""
        if not steps:
            raise ValueError("EpisodeRecord.from_steps: no steps")
        arrays: dict[str, Any] = {}
        for name in _STEP_FIELDS:
            values = [getattr(s, name) for s in steps]
            present = [v is not None for v in values]
            if any(present) and not all(present):
                raise ValueError(f"EpisodeRecord.{name}: given for some steps but not all")
            arrays[name] = np.stack(values) if all(present) else None
        reward_names = list(steps[0].rewards)
        if any(list(s.rewards) != reward_names for s in steps):
            raise ValueError("EpisodeRecord.rewards: reward terms differ between steps")
        rewards = {k: np.array([s.rewards[k] for s in steps]) for k in reward_names}
        scene_fields = {name: getattr(scene, name) for name in (*_SCENE_FIELDS, *_SCENE_SCALARS)}
        return cls(
            **arrays,
            **scene_fields,
            rewards=rewards,
            metrics=dict(metrics or {}),
            events=list(events or []),
            meta=dict(meta or {}),
        )
