"""Write episodes to MCAP files that Foxglove opens as they are and that sfw_rl reads back losslessly.

Messages are JSON with JSON Schemas (see :mod:`sfw_rl.record.schemas`): the ``foxglove.*`` topics drive
Foxglove's 3D / Log panels, the ``sfw_rl.*`` topics carry the exact numbers (weights, cost terms, rewards,
people, candidates) for plots and for :func:`sfw_rl.record.mcap_reader.read_episode`.

The streaming :class:`McapEpisodeWriter` is meant to run inside the simulation loop. Chunks are small
(256 KiB by default) and each finished chunk is handed to the OS at once, so a process that is killed
mid-episode leaves a file that is readable up to its last complete chunk (the config and the static
scene are in an attachment written before the first step).
"""

from __future__ import annotations

import base64
import json
import math
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from mcap import writer as mcap_writer
from mcap.writer import CompressionType, Writer

from sfw_rl.record import style
from sfw_rl.record.episode import COST_NAMES, WEIGHT_NAMES, EpisodeRecord, EpisodeScene, StepRecord
from sfw_rl.record.schemas import (
    EPISODE_ATTACHMENT,
    EPISODE_FORMAT,
    EPISODE_FORMAT_VERSION,
    LOG_LEVELS,
    ROBOT_FRAME,
    STEP_KEYS,
    TOPICS,
    WORLD_FRAME,
    schema_bytes,
)

DEFAULT_CHUNK_SIZE = 256 * 1024
_PEOPLE_HEIGHT = 1.0
_ROBOT_HEIGHT = 0.3
_LINE_THICKNESS = 0.03


def _compression(name: str) -> CompressionType:
    """The requested compression, or the next available one (zstd > lz4 > none) with a warning.

    mcap only soft-depends on zstandard and lz4; a missing one should cost file size, not the run.
    """
    wanted = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
    if name not in wanted:
        raise ValueError(f"compression: expected one of {list(wanted)}, got {name!r}")
    available = {"zstd": mcap_writer.zstandard is not None, "lz4": mcap_writer.lz4 is not None, "none": True}
    fallbacks = list(wanted)[list(wanted).index(name) :]
    chosen = next(c for c in fallbacks if available[c])
    if chosen != name:
        warnings.warn(
            f"MCAP compression {name!r} unavailable (package missing); using {chosen!r}", stacklevel=3
        )
    return wanted[chosen]


def _nulls(a: np.ndarray, finite: np.ndarray) -> list[Any]:
    """Nested lists with null where ``finite`` is False: JSON has no inf/nan (Foxglove rejects them)."""
    if finite.all():
        return a.tolist()
    obj = a.astype(object)
    obj[~finite] = None
    return obj.tolist()


def _exact(a: Any) -> list[Any]:
    """JSON numbers that read back as the same float32, with 9 significant digits instead of 17.

    Nine digits (FLT_DECIMAL_DIG) identify every float32, and formatting floats is most of the cost of
    writing a step: the shorter decimals cut that and the file size by about a third.
    """
    a = np.asarray(a, dtype=np.float64)
    finite = np.isfinite(a)
    magnitude = np.floor(np.log10(np.abs(np.where(finite & (a != 0.0), a, 1.0))))
    scale = 10.0 ** (8.0 - magnitude)
    with np.errstate(invalid="ignore"):  # inf * scale etc.; those entries become null
        return _nulls(np.round(a * scale) / scale, finite)


def _named(names: Sequence[str], values: Any) -> dict[str, Any]:
    """``{name: value}`` with :func:`_exact` numbers: the flat layout of the sfw_rl.* topics."""
    return dict(zip(names, _exact(values), strict=True))


def _display(a: Any) -> list[Any]:
    """Geometry that is only drawn (scene, poses for the 3D panel): millimetres are plenty."""
    a = np.asarray(a, dtype=np.float64)
    return _nulls(np.round(a, 3), np.isfinite(a))


def _ns(t: float) -> int:
    return int(round(float(t) * 1e9))


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _drawn(v: float) -> float | None:
    """One drawn quantity, rounded like :func:`_display` (plain Python: cheaper for a few scalars)."""
    return round(v, 3) if math.isfinite(v) else None


def _pose(x: float, y: float, yaw: float = 0.0, z: float = 0.0) -> dict[str, Any]:
    """A foxglove.Pose for drawing: planar position, rotation about z."""
    orientation = {"x": 0.0, "y": 0.0, "z": _drawn(math.sin(yaw / 2.0)), "w": _drawn(math.cos(yaw / 2.0))}
    return {"position": {"x": _drawn(x), "y": _drawn(y), "z": z}, "orientation": orientation}


def _color(rgba: Sequence[float]) -> dict[str, float]:
    r, g, b, a = (round(float(c), 3) for c in rgba)
    return {"r": r, "g": g, "b": b, "a": a}


def _line(xy: list[list[float]], color: dict[str, float], *, line_type: int = 0) -> dict[str, Any]:
    """A foxglove.LinePrimitive (0 = LINE_STRIP, 2 = LINE_LIST) through world points (see _display)."""
    return {
        "type": line_type,
        "pose": _IDENTITY,
        "thickness": _LINE_THICKNESS,
        "scale_invariant": False,
        "points": [{"x": x, "y": y, "z": 0.0} for x, y in xy],
        "color": color,
        "colors": [],
        "indices": [],
    }


def _cylinder(x: float, y: float, radius: float, height: float, color: dict[str, float]) -> dict[str, Any]:
    return {
        "pose": _pose(x, y, z=height / 2.0),
        "size": {"x": 2.0 * radius, "y": 2.0 * radius, "z": height},
        "bottom_scale": 1.0,
        "top_scale": 1.0,
        "color": color,
    }


def _arrow(
    x: float, y: float, yaw: float, length: float, color: dict[str, float], z: float
) -> dict[str, Any]:
    return {
        "pose": _pose(x, y, yaw, z),
        "shaft_length": round(0.7 * length, 3),
        "shaft_diameter": 0.05,
        "head_length": round(0.3 * length, 3),
        "head_diameter": 0.12,
        "color": color,
    }


def _entity(eid: str, stamp: dict[str, int], **primitives: list[dict[str, Any]]) -> dict[str, Any]:
    """A foxglove.SceneEntity with every field present (lifetime 0: kept until replaced by id)."""
    entity: dict[str, Any] = {
        "timestamp": stamp,
        "frame_id": WORLD_FRAME,
        "id": eid,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [],
        **{
            k: []
            for k in ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models")
        },
    }
    entity.update(primitives)
    return entity


_IDENTITY = _pose(0.0, 0.0)
_ROBOT_COLOR, _PEOPLE_COLOR = _color(style.ROBOT), _color(style.PEOPLE)


def _json_default(obj: Any) -> Any:
    """Let configs carry numpy scalars/arrays and paths into the JSON attachment."""
    if isinstance(obj, (np.generic, np.ndarray)):
        return obj.tolist()
    return str(obj)


def _flatten(meta: dict[str, Any], prefix: str = "") -> dict[str, str]:
    """Nested config -> flat ``{"config.planner.v_max": "0.6"}``, the str->str form MCAP metadata needs."""
    flat: dict[str, str] = {}
    for key, value in meta.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(_flatten(value, f"{name}."))
        else:
            flat[name] = value if isinstance(value, str) else json.dumps(value, default=_json_default)
    return flat


class McapEpisodeWriter:
    """Streams one episode to ``path``: construct, ``write_step`` per step, ``close(metrics)`` at the end.

    Use it as a context manager: leaving the block (also through an exception) finishes the file with
    its index; a hard kill leaves a file readable up to its last complete chunk.
    """

    def __init__(
        self,
        path: str | Path,
        meta: dict[str, Any],
        scene: EpisodeScene,
        *,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        compression: str = "zstd",
    ) -> None:
        self.path = Path(path)
        self.scene = scene
        self.steps_written = 0
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._layout: dict[str, Any] | None = None
        self._last_ns = 0
        self._closed = False
        self._file = open(self.path, "wb")  # owned until close()
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=_compression(compression))
        self._writer.start(profile="", library="sfw_rl")
        self._writer.add_metadata("config", _flatten(meta))
        episode = {
            "format": EPISODE_FORMAT,
            "version": EPISODE_FORMAT_VERSION,
            "meta": meta,
            "scene": scene.to_json(),
        }
        self._writer.add_attachment(
            create_time=time.time_ns(),
            log_time=0,
            name=EPISODE_ATTACHMENT,
            media_type="application/json",
            data=json.dumps(episode, default=_json_default, allow_nan=False).encode(),
        )
        self._publish("/scene/static", 0, 0, self._static_scene())
        self._file.flush()

    def __enter__(self) -> McapEpisodeWriter:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    def _publish(self, topic: str, ns: int, seq: int, message: dict[str, Any]) -> None:
        """Channels are registered on first use, so a file never lists topics it has no data for."""
        channel = self._channels.get(topic)
        if channel is None:
            name = TOPICS[topic]
            if name not in self._schemas:
                self._schemas[name] = self._writer.register_schema(name, "jsonschema", schema_bytes(name))
            channel = self._channels[topic] = self._writer.register_channel(
                topic, "json", self._schemas[name]
            )
        data = json.dumps(message, separators=(",", ":"), allow_nan=False).encode()
        self._writer.add_message(channel, log_time=ns, data=data, publish_time=ns, sequence=seq)

    def _check_layout(self, step: StepRecord) -> None:
        """Every step must have the shapes of the first one: readers stack them into [T, ...] arrays."""
        layout: dict[str, Any] = {
            name: None if getattr(step, name) is None else getattr(step, name).shape
            for name in ("people_pos", "lidar_ranges", "candidates", "waypoint")
        }
        layout["rewards"] = tuple(step.rewards)
        if self._layout is None:
            n_people = len(self.scene.people_radius)
            if layout["people_pos"][0] != n_people:
                raise ValueError(
                    f"McapEpisodeWriter.write_step: people_pos has {layout['people_pos'][0]} slots, "
                    f"scene.people_radius has {n_people}"
                )
            reserved = set(STEP_KEYS) & set(step.rewards)
            if reserved:
                raise ValueError(
                    f"McapEpisodeWriter.write_step: reward term name {sorted(reserved)[0]!r} is reserved"
                )
            self._layout = layout
            return
        for name, first in self._layout.items():
            if layout[name] != first:
                raise ValueError(
                    f"McapEpisodeWriter.write_step: {name} is {layout[name]}, first step had {first}"
                )

    def write_step(self, step: StepRecord) -> None:
        """Write one step's messages; call in step order."""
        if self._closed:
            raise RuntimeError(f"{self.path}: write_step after close")
        if not step.t >= 0.0:
            raise ValueError(
                f"McapEpisodeWriter.write_step: t must be >= 0 (MCAP times are unsigned), got {step.t}"
            )
        self._check_layout(step)
        ns, seq = _ns(step.t), step.step
        stamp = _stamp(ns)
        head = {"timestamp": stamp, "step": seq}
        x, y, yaw = step.robot_pose.tolist()
        pose = _pose(x, y, yaw)
        publish = self._publish

        publish(
            "/tf",
            ns,
            seq,
            {
                "timestamp": stamp,
                "parent_frame_id": WORLD_FRAME,
                "child_frame_id": ROBOT_FRAME,
                "translation": pose["position"],
                "rotation": pose["orientation"],
            },
        )
        publish("/robot/pose", ns, seq, {"timestamp": stamp, "frame_id": WORLD_FRAME, "pose": pose})
        state = _named(("x", "y", "yaw", "v", "w"), np.concatenate([step.robot_pose, step.robot_vel]))
        publish("/robot/state", ns, seq, {**head, **state})
        publish("/robot/cmd_vel", ns, seq, {**head, **_named(("v", "w"), step.cmd)})
        people = {"position": _exact(step.people_pos), "velocity": _exact(step.people_vel)}
        publish("/people", ns, seq, {**head, **people, "active": step.people_mask.tolist()})
        sc = self.scene
        publish(
            "/lidar/scan",
            ns,
            seq,
            {
                "timestamp": stamp,
                "frame_id": WORLD_FRAME,
                "pose": pose,  # the scan origin is the robot: no TF lookup needed to draw it
                "start_angle": sc.lidar_angle_min,
                "end_angle": sc.lidar_angle_min
                + sc.lidar_angle_increment * max(len(step.lidar_ranges) - 1, 0),
                "ranges": _exact(step.lidar_ranges),
                "intensities": [],
            },
        )
        publish("/agent/weights", ns, seq, {**head, **_named(WEIGHT_NAMES, step.weights)})
        total_cost = np.dot(step.weights.astype(np.float64), step.cost_terms)
        costs = _named((*COST_NAMES, "J"), np.append(step.cost_terms, total_cost))
        publish("/planner/cost_terms", ns, seq, {**head, **costs})
        if step.candidates is not None:
            points = base64.b64encode(step.candidates.astype("<f4").tobytes()).decode()
            candidates = {
                "costs": _exact(step.candidate_costs),
                "shape": list(step.candidates.shape),
                "points": points,
            }
            publish("/planner/candidates", ns, seq, {**head, **candidates})
        if step.waypoint is not None:
            position = _named(("x", "y", "z"), [*step.waypoint, 0.0])
            waypoint_pose = {"position": position, "orientation": _IDENTITY["orientation"]}
            publish(
                "/planner/waypoint",
                ns,
                seq,
                {"timestamp": stamp, "frame_id": WORLD_FRAME, "pose": waypoint_pose},
            )
        if step.rewards:
            publish(
                "/reward/terms", ns, seq, {**head, **_named(tuple(step.rewards), list(step.rewards.values()))}
            )
        publish("/scene", ns, seq, self._step_scene(step, stamp))

        self._last_ns = max(self._last_ns, ns)
        self.steps_written += 1
        self._file.flush()  # a finished chunk reaches the OS now, not at close: survives a kill

    def write_event(self, t: float, text: str) -> None:
        """An episode event ("collision with person 2", "goal reached") as a foxglove.Log line."""
        ns = _ns(t)
        level = LOG_LEVELS[style.event_level(text)]
        message = {
            "timestamp": _stamp(ns),
            "level": level,
            "message": text,
            "name": "sfw_rl",
            "file": "",
            "line": 0,
        }
        self._publish("/events", ns, 0, message)

    def close(self, metrics: dict[str, float] | None = None) -> None:
        """Write the metrics (once, at the last step's time) and the index; idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            if metrics:
                numbers = np.array(list(metrics.values()), dtype=np.float64)  # a few float64s: all digits
                values = dict(zip(metrics, _nulls(numbers, np.isfinite(numbers)), strict=True))
                message = {"timestamp": _stamp(self._last_ns), "steps": self.steps_written, "metrics": values}
                self._publish("/episode/metrics", self._last_ns, self.steps_written, message)
                self._writer.add_metadata("metrics", {k: repr(float(v)) for k, v in metrics.items()})
            self._writer.finish()
        finally:
            self._file.close()

    def _static_scene(self) -> dict[str, Any]:
        """Walls, global path and goal on their own topic, so seeking in Foxglove never loses them."""
        sc, stamp = self.scene, _stamp(0)
        goal = _cylinder(float(sc.goal[0]), float(sc.goal[1]), 0.3, 0.05, _color(style.GOAL))
        entities = [
            _entity(
                "walls",
                stamp,
                lines=[_line(_display(sc.walls.reshape(-1, 2)), _color(style.WALLS), line_type=2)],
            ),
            _entity("global_path", stamp, lines=[_line(_display(sc.global_path), _color(style.GLOBAL_PATH))]),
            _entity("goal", stamp, cylinders=[goal]),
        ]
        return {"deletions": [], "entities": entities}

    def _step_scene(self, step: StepRecord, stamp: dict[str, int]) -> dict[str, Any]:
        """Robot, people (with velocity arrows), candidate rollouts coloured by cost, waypoint."""
        sc = self.scene
        x, y, yaw = step.robot_pose.tolist()
        r = sc.robot_radius
        robot = _entity(
            "robot",
            stamp,
            cylinders=[_cylinder(x, y, r, _ROBOT_HEIGHT, _ROBOT_COLOR)],
            arrows=[_arrow(x, y, yaw, 1.5 * r, _ROBOT_COLOR, _ROBOT_HEIGHT)],
        )
        active = np.flatnonzero(step.people_mask)
        pos, vel = step.people_pos[active].tolist(), step.people_vel[active]
        heading = np.arctan2(vel[:, 1], vel[:, 0]).tolist()
        speed = np.linalg.norm(vel, axis=1).tolist()
        radius = sc.people_radius[active].tolist()
        people = _entity(
            "people",
            stamp,
            cylinders=[
                _cylinder(px, py, pr, _PEOPLE_HEIGHT, _PEOPLE_COLOR)
                for (px, py), pr in zip(pos, radius, strict=True)
            ],
            arrows=[
                _arrow(px, py, h, s, _PEOPLE_COLOR, _PEOPLE_HEIGHT)
                for (px, py), h, s in zip(pos, heading, speed, strict=True)
                if s > 1e-3
            ],
        )
        entities = [robot, people]
        if step.candidates is not None:
            rgba = np.round(style.cost_colors(step.candidate_costs), 3).tolist()
            colors = [{"r": r, "g": g, "b": b, "a": a} for r, g, b, a in rgba]
            lines = [_line(c, color) for c, color in zip(_display(step.candidates), colors, strict=True)]
            entities.append(_entity("candidates", stamp, lines=lines))
        if step.waypoint is not None:
            wx, wy = step.waypoint.tolist()
            sphere = {
                "pose": _pose(wx, wy, z=0.1),
                "size": {"x": 0.2, "y": 0.2, "z": 0.2},
                "color": _color(style.WAYPOINT),
            }
            entities.append(_entity("waypoint", stamp, spheres=[sphere]))
        return {"deletions": [], "entities": entities}


def write_episode(
    path: str | Path,
    record: EpisodeRecord,
    *,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    compression: str = "zstd",
) -> Path:
    """Write a whole episode (one file per episode); events go out right after the step they fall in."""
    after_step = np.searchsorted(record.t, [t for t, _ in record.events], side="left")
    by_step: dict[int, list[tuple[float, str]]] = {}
    for i, event in zip(np.minimum(after_step, record.num_steps - 1).tolist(), record.events, strict=True):
        by_step.setdefault(i, []).append(event)
    with McapEpisodeWriter(
        path, record.meta, record.scene(), chunk_size=chunk_size, compression=compression
    ) as w:
        for i in range(record.num_steps):
            w.write_step(record.step_record(i))
            for t, text in by_step.get(i, []):
                w.write_event(t, text)
        w.close(record.metrics)
    return Path(path)
