"""JSON Schemas and topic names of an sfw_rl MCAP recording.

The ``foxglove.*`` schemas mirror the structure of Foxglove's well-known message schemas (same titles,
field names and enum values), which is what makes Foxglove's 3D, Log and Plot panels recognise the
topics without any extension. The ``sfw_rl.*`` schemas describe the project's own numeric topics, kept
flat so that Foxglove plot paths stay short (``/agent/weights.w_s``).
"""

from __future__ import annotations

import json
from typing import Any

from sfw_rl.record.episode import COST_NAMES, WEIGHT_NAMES

# topic -> schema name; the order is the channel registration order
TOPICS: dict[str, str] = {
    "/tf": "foxglove.FrameTransform",
    "/robot/pose": "foxglove.PoseInFrame",
    "/robot/state": "sfw_rl.RobotState",
    "/robot/cmd_vel": "sfw_rl.Velocity2D",
    "/people": "sfw_rl.People",
    "/lidar/scan": "foxglove.LaserScan",
    "/agent/weights": "sfw_rl.CostWeights",
    "/planner/cost_terms": "sfw_rl.CostTerms",
    "/planner/candidates": "sfw_rl.PlannerCandidates",
    "/planner/waypoint": "foxglove.PoseInFrame",
    "/reward/terms": "sfw_rl.RewardTerms",
    "/scene/static": "foxglove.SceneUpdate",
    "/scene": "foxglove.SceneUpdate",
    "/events": "foxglove.Log",
    "/episode/metrics": "sfw_rl.EpisodeMetrics",
}

WORLD_FRAME = "world"
ROBOT_FRAME = "base_link"
EPISODE_ATTACHMENT = "episode.json"
EPISODE_FORMAT = "sfw_rl.episode"
EPISODE_FORMAT_VERSION = 1
STEP_KEYS = ("timestamp", "step")
"""Keys every per-step sfw_rl message carries; reward terms may not use these names."""

LOG_LEVELS = {"unknown": 0, "debug": 1, "info": 2, "warning": 3, "error": 4, "fatal": 5}

_NUM = {"type": "number"}
_INT = {"type": "integer"}
_STR = {"type": "string"}
_BOOL = {"type": "boolean"}


def _obj(title: str, **properties: Any) -> dict[str, Any]:
    return {"title": title, "type": "object", "properties": properties}


def _arr(items: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": items}


def _enum(title: str, **values: int) -> dict[str, Any]:
    return {"title": title, "oneOf": [{"title": k, "const": v} for k, v in values.items()]}


_TIME = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999},
    },
}
_DURATION = {
    "type": "object",
    "title": "duration",
    "properties": {"sec": _INT, "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}},
}
_VECTOR3 = _obj("foxglove.Vector3", x=_NUM, y=_NUM, z=_NUM)
_POINT3 = _obj("foxglove.Point3", x=_NUM, y=_NUM, z=_NUM)
_QUATERNION = _obj("foxglove.Quaternion", x=_NUM, y=_NUM, z=_NUM, w=_NUM)
_POSE = _obj("foxglove.Pose", position=_VECTOR3, orientation=_QUATERNION)
_COLOR = _obj("foxglove.Color", r=_NUM, g=_NUM, b=_NUM, a=_NUM)
_INDICES = _arr({"type": "integer", "minimum": 0})

_ARROW = _obj(
    "foxglove.ArrowPrimitive",
    pose=_POSE,
    shaft_length=_NUM,
    shaft_diameter=_NUM,
    head_length=_NUM,
    head_diameter=_NUM,
    color=_COLOR,
)
_CUBE = _obj("foxglove.CubePrimitive", pose=_POSE, size=_VECTOR3, color=_COLOR)
_SPHERE = _obj("foxglove.SpherePrimitive", pose=_POSE, size=_VECTOR3, color=_COLOR)
_CYLINDER = _obj(
    "foxglove.CylinderPrimitive", pose=_POSE, size=_VECTOR3, bottom_scale=_NUM, top_scale=_NUM, color=_COLOR
)
_LINE = _obj(
    "foxglove.LinePrimitive",
    type=_enum("foxglove.LineType", LINE_STRIP=0, LINE_LOOP=1, LINE_LIST=2),
    pose=_POSE,
    thickness=_NUM,
    scale_invariant=_BOOL,
    points=_arr(_POINT3),
    color=_COLOR,
    colors=_arr(_COLOR),
    indices=_INDICES,
)
_TRIANGLES = _obj(
    "foxglove.TriangleListPrimitive",
    pose=_POSE,
    points=_arr(_POINT3),
    color=_COLOR,
    colors=_arr(_COLOR),
    indices=_INDICES,
)
_TEXT = _obj(
    "foxglove.TextPrimitive",
    pose=_POSE,
    billboard=_BOOL,
    font_size=_NUM,
    scale_invariant=_BOOL,
    color=_COLOR,
    text=_STR,
)
_MODEL = _obj(
    "foxglove.ModelPrimitive",
    pose=_POSE,
    scale=_VECTOR3,
    color=_COLOR,
    override_color=_BOOL,
    url=_STR,
    media_type=_STR,
    data={"type": "string", "contentEncoding": "base64"},
)
_SCENE_ENTITY = _obj(
    "foxglove.SceneEntity",
    timestamp=_TIME,
    frame_id=_STR,
    id=_STR,
    lifetime=_DURATION,
    frame_locked=_BOOL,
    metadata=_arr(_obj("foxglove.KeyValuePair", key=_STR, value=_STR)),
    arrows=_arr(_ARROW),
    cubes=_arr(_CUBE),
    spheres=_arr(_SPHERE),
    cylinders=_arr(_CYLINDER),
    lines=_arr(_LINE),
    triangles=_arr(_TRIANGLES),
    texts=_arr(_TEXT),
    models=_arr(_MODEL),
)
_SCENE_DELETION = _obj(
    "foxglove.SceneEntityDeletion",
    timestamp=_TIME,
    type=_enum("foxglove.SceneEntityDeletionType", MATCHING_ID=0, ALL=1),
    id=_STR,
)


def _numbers(title: str, names: tuple[str, ...]) -> dict[str, Any]:
    return _obj(title, timestamp=_TIME, step=_INT, **{n: _NUM for n in names})


_NULLABLE_NUM = {"type": ["number", "null"]}
_XY = {"type": "array", "items": _NUM, "minItems": 2, "maxItems": 2}

SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.FrameTransform": _obj(
        "foxglove.FrameTransform",
        timestamp=_TIME,
        parent_frame_id=_STR,
        child_frame_id=_STR,
        translation=_VECTOR3,
        rotation=_QUATERNION,
    ),
    "foxglove.PoseInFrame": _obj("foxglove.PoseInFrame", timestamp=_TIME, frame_id=_STR, pose=_POSE),
    "foxglove.LaserScan": _obj(
        "foxglove.LaserScan",
        timestamp=_TIME,
        frame_id=_STR,
        pose=_POSE,
        start_angle=_NUM,
        end_angle=_NUM,
        ranges=_arr(_NUM),
        intensities=_arr(_NUM),
    ),
    "foxglove.SceneUpdate": _obj(
        "foxglove.SceneUpdate", deletions=_arr(_SCENE_DELETION), entities=_arr(_SCENE_ENTITY)
    ),
    "foxglove.Log": _obj(
        "foxglove.Log",
        timestamp=_TIME,
        level=_enum("foxglove.LogLevel", **{k.upper(): v for k, v in LOG_LEVELS.items()}),
        message=_STR,
        name=_STR,
        file=_STR,
        line={"type": "integer", "minimum": 0},
    ),
    "sfw_rl.RobotState": _numbers("sfw_rl.RobotState", ("x", "y", "yaw", "v", "w")),
    "sfw_rl.Velocity2D": _numbers("sfw_rl.Velocity2D", ("v", "w")),
    "sfw_rl.People": _obj(
        "sfw_rl.People",
        timestamp=_TIME,
        step=_INT,
        position=_arr(_XY),
        velocity=_arr(_XY),
        active=_arr(_BOOL),
    ),
    "sfw_rl.CostWeights": _numbers("sfw_rl.CostWeights", WEIGHT_NAMES),
    "sfw_rl.CostTerms": _numbers("sfw_rl.CostTerms", (*COST_NAMES, "J")),
    "sfw_rl.PlannerCandidates": _obj(
        "sfw_rl.PlannerCandidates",
        timestamp=_TIME,
        step=_INT,
        costs={**_arr(_NULLABLE_NUM), "description": "J of each candidate; null = rejected (infinite cost)"},
        shape={**_arr(_INT), "description": "[C, K, 2] of points"},
        points={
            "type": "string",
            "contentEncoding": "base64",
            "description": "x, y of every rollout point: little-endian float32, C-order [C, K, 2]",
        },
    ),
    "sfw_rl.RewardTerms": {
        **_obj("sfw_rl.RewardTerms", timestamp=_TIME, step=_INT),
        "additionalProperties": _NUM,
        "description": "One number per reward term (r_d, r_h, ..., total)",
    },
    "sfw_rl.EpisodeMetrics": _obj(
        "sfw_rl.EpisodeMetrics",
        timestamp=_TIME,
        steps=_INT,
        metrics={"type": "object", "additionalProperties": _NULLABLE_NUM},
    ),
}


def schema_bytes(name: str) -> bytes:
    return json.dumps(SCHEMAS[name], separators=(",", ":")).encode()
