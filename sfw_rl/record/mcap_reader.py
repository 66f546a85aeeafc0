"""Read an sfw_rl MCAP recording back into an :class:`EpisodeRecord`, also when the writer was killed.

A killed writer never wrote the summary (index, footer) at the end of the file, and its last chunk may
be cut in half. ``mcap.reader.make_reader`` starts by seeking to that footer, so it cannot read such a
file; instead the data section is read linearly: the file is first cut after its last whole record,
then ``mcap``'s ``StreamReader`` decodes records up to the ``EndOfFile`` it raises there. A complete
file reads through its footer the same way, so both cases share one code path.
"""

from __future__ import annotations

import base64
import io
import json
import struct
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import EndOfFile
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Message
from mcap.stream_reader import MAGIC_SIZE, StreamReader

from sfw_rl.record.episode import COST_NAMES, WEIGHT_NAMES, EpisodeRecord
from sfw_rl.record.schemas import EPISODE_ATTACHMENT, EPISODE_FORMAT, EPISODE_FORMAT_VERSION

_MAGIC = b"\x89MCAP0\r\n"
_RECORD_HEAD = struct.Struct("<BQ")  # opcode, length
_REQUIRED = (
    "/robot/state",
    "/robot/cmd_vel",
    "/people",
    "/lidar/scan",
    "/agent/weights",
    "/planner/cost_terms",
)
_OPTIONAL = ("/planner/candidates", "/planner/waypoint", "/reward/terms")
_DECODED = frozenset(
    (*_REQUIRED, *_OPTIONAL, "/events", "/episode/metrics")
)  # the rest is derived display data


class RecordingError(ValueError):
    """A file is not a readable sfw_rl recording; the message is one line naming the file."""


@dataclass
class ReadResult:
    """What :func:`read_episode` found: the episode, how many whole steps, and whether the file ended."""

    record: EpisodeRecord
    steps: int
    complete: bool  # False: the writer was interrupted; ``record`` holds the steps up to the last chunk


def _whole_records(data: bytes, path: Path) -> tuple[int, bool]:
    """Length of the longest prefix made of whole records, and whether that prefix ends the file."""
    if not data.startswith(_MAGIC):
        raise RecordingError(f"{path}: not an MCAP file (bad magic bytes)")
    pos = MAGIC_SIZE
    while pos + _RECORD_HEAD.size <= len(data):
        opcode, length = _RECORD_HEAD.unpack_from(data, pos)
        end = pos + _RECORD_HEAD.size + length
        if end > len(data):
            break
        if opcode == Opcode.FOOTER:
            if data[end : end + MAGIC_SIZE] == _MAGIC:
                return end + MAGIC_SIZE, True
            break  # footer without closing magic: treat as cut before the footer
        pos = end
    return pos, False


def _decode(path: Path) -> tuple[dict[str, list[tuple[int, dict[str, Any]]]], dict[str, Any], bool]:
    """(topic -> [(log_time, message)], episode attachment, complete) from one linear pass."""
    data = path.read_bytes()
    prefix, complete = _whole_records(data, path)
    by_topic: dict[str, list[tuple[int, dict[str, Any]]]] = defaultdict(list)
    channels: dict[int, str] = {}
    episode: dict[str, Any] | None = None
    try:
        for record in StreamReader(io.BytesIO(data[:prefix]), validate_crcs=True).records:
            if isinstance(record, Channel):
                channels[record.id] = record.topic
            elif isinstance(record, Message) and channels[record.channel_id] in _DECODED:
                by_topic[channels[record.channel_id]].append((record.log_time, json.loads(record.data)))
            elif isinstance(record, Attachment) and record.name == EPISODE_ATTACHMENT:
                episode = json.loads(record.data)
    except EndOfFile:
        if complete:
            raise RecordingError(f"{path}: unexpected end of data before the footer") from None
    except Exception as e:  # bad CRC, zstd/lz4 or JSON errors, unknown channel: all mean a corrupt file
        raise RecordingError(f"{path}: corrupt MCAP data ({type(e).__name__}: {e})") from None
    if episode is None or episode.get("format") != EPISODE_FORMAT:
        raise RecordingError(f"{path}: not an sfw_rl episode recording (no {EPISODE_ATTACHMENT} attachment)")
    if episode.get("version") != EPISODE_FORMAT_VERSION:
        raise RecordingError(f"{path}: episode format version {episode.get('version')} is not supported")
    return by_topic, episode, complete


def _floats(values: list[Any], *, null: float = np.nan) -> np.ndarray:
    """JSON numbers (null for non-finite, see the writer) -> float array with ``null`` for the gaps."""
    a = np.array(values, dtype=np.float64)
    return np.where(np.isnan(a), null, a)


def _candidate_points(message: dict[str, Any]) -> np.ndarray:
    return np.frombuffer(base64.b64decode(message["points"]), dtype="<f4").reshape(message["shape"])


def read_episode(path: str | Path) -> ReadResult:
    """Read a recording written by :mod:`sfw_rl.record.mcap_writer` (complete or cut short).

    Messages are taken in file order (the writer writes steps in order). Only steps present on every
    per-step topic are kept, so all arrays share one T even when the file was cut inside a step.
    """
    path = Path(path)
    try:
        by_topic, episode, complete = _decode(path)
    except OSError as e:
        raise RecordingError(f"{path}: cannot read ({e.strerror or e})") from None
    present = [*_REQUIRED, *(t for t in _OPTIONAL if by_topic.get(t))]
    steps = min(len(by_topic.get(t, ())) for t in present)
    if steps == 0:
        raise RecordingError(f"{path}: no complete step in the file (written for less than one chunk?)")
    msg = {t: [m for _, m in by_topic[t][:steps]] for t in present}

    state = _floats([[m[k] for k in ("x", "y", "yaw", "v", "w")] for m in msg["/robot/state"]])
    cmd = _floats([[m["v"], m["w"]] for m in msg["/robot/cmd_vel"]])
    people = msg["/people"]
    candidates = msg.get("/planner/candidates")
    waypoint = msg.get("/planner/waypoint")
    rewards = msg.get("/reward/terms", [])
    reward_names = [k for k in rewards[0] if k not in ("timestamp", "step")] if rewards else []
    metrics_msgs = by_topic.get("/episode/metrics", [])
    metrics = (
        {k: np.nan if v is None else v for k, v in metrics_msgs[-1][1]["metrics"].items()}
        if metrics_msgs
        else {}
    )
    scene = episode["scene"]
    n_people = len(scene["people_radius"])

    record = EpisodeRecord(
        t=np.array([ns for ns, _ in by_topic["/robot/state"][:steps]]) / 1e9,
        step=[m["step"] for m in msg["/robot/state"]],
        robot_pose=state[:, :3],
        robot_vel=state[:, 3:],
        cmd=cmd,
        people_pos=_floats([m["position"] for m in people]).reshape(steps, n_people, 2),
        people_vel=_floats([m["velocity"] for m in people]).reshape(steps, n_people, 2),
        people_mask=np.array([m["active"] for m in people], dtype=bool).reshape(steps, n_people),
        lidar_ranges=_floats([m["ranges"] for m in msg["/lidar/scan"]], null=np.inf),
        weights=_floats([[m[k] for k in WEIGHT_NAMES] for m in msg["/agent/weights"]]),
        cost_terms=_floats([[m[k] for k in COST_NAMES] for m in msg["/planner/cost_terms"]]),
        candidates=None if candidates is None else np.stack([_candidate_points(m) for m in candidates]),
        candidate_costs=None
        if candidates is None
        else _floats([m["costs"] for m in candidates], null=np.inf),
        waypoint=None
        if waypoint is None
        else _floats([[m["pose"]["position"][k] for k in "xy"] for m in waypoint]),
        rewards={k: _floats([m[k] for m in rewards]) for k in reward_names},
        metrics=metrics,
        events=[
            (ns / 1e9, m["message"]) for ns, m in sorted(by_topic.get("/events", []), key=lambda e: e[0])
        ],
        meta=episode["meta"],
        **scene,
    )
    return ReadResult(record=record, steps=steps, complete=complete)
