"""Convert an episode to a Rerun ``.rrd`` recording with a ready-made layout (rerun-sdk 0.41).

Everything per step is sent with ``send_columns`` (one call per entity for the whole episode, with
per-step partitions for variable-length batches such as the visible people or lidar hits) rather than
``log`` per step and entity: that is what keeps a 500-step conversion in the tens of milliseconds.

Timelines: ``step`` (sequence) and ``sim_time`` (duration, seconds). The recording carries a default
blueprint: the 2D world, the SFW weights, the chosen trajectory's cost terms, the reward terms and the
event log side by side.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from sfw_rl.record import style
from sfw_rl.record.episode import COST_NAMES, WEIGHT_NAMES, EpisodeRecord
from sfw_rl.record.mcap_reader import read_episode

APPLICATION_ID = "sfw_rl"
_LEVELS = {"info": rr.TextLogLevel.INFO, "warning": rr.TextLogLevel.WARN, "error": rr.TextLogLevel.ERROR}


def _rgba8(rgba: tuple[float, ...] | np.ndarray) -> np.ndarray:
    return np.round(np.asarray(rgba) * 255.0).astype(np.uint8)


def _times(record: EpisodeRecord, rows: np.ndarray | None = None) -> list[rr.TimeColumn]:
    """Both timelines for the given step rows (all steps by default)."""
    idx = np.arange(record.num_steps) if rows is None else rows
    return [
        rr.TimeColumn("step", sequence=record.step[idx]),
        rr.TimeColumn("sim_time", duration=record.t[idx].astype(np.float64)),
    ]


def blueprint(record: EpisodeRecord) -> rrb.Blueprint:
    """World on the left; weights, cost terms, rewards and the event log on the right."""
    plots: list[rrb.View | rrb.Container] = [
        rrb.TimeSeriesView(origin="weights", name="SFW weights (agent action)"),
        rrb.TimeSeriesView(origin="costs", name="Cost terms of the chosen trajectory"),
    ]
    if record.rewards:
        plots.append(rrb.TimeSeriesView(origin="reward", name="Reward terms"))
    plots.append(
        rrb.Tabs(
            rrb.TextLogView(origin="events", name="Events"),
            rrb.TimeSeriesView(origin="velocity", name="Velocity"),
            rrb.TextDocumentView(origin="episode", name="Episode"),
        )
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial2DView(origin="/", contents="/world/**", name="World"),
            rrb.Vertical(*plots),
            column_shares=[3, 2],
        ),
        collapse_panels=False,
    )


def _static(rec: rr.RecordingStream, record: EpisodeRecord) -> None:
    # Rerun's 2D views draw +y downwards (image convention); mirroring the world root once shows the
    # map as seen from above (+y up) while hovering still reports the logged coordinates.
    rec.log("world", rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
    walls = record.walls.reshape(-1, 2, 2)
    rec.log("world/walls", rr.LineStrips2D(walls, radii=0.04, colors=_rgba8(style.WALLS)), static=True)
    rec.log(
        "world/global_path",
        rr.LineStrips2D([record.global_path], radii=0.02, colors=_rgba8(style.GLOBAL_PATH)),
        static=True,
    )
    rec.log("world/goal", rr.Points2D([record.goal], radii=0.3, colors=_rgba8(style.GOAL)), static=True)
    meta = record.meta
    rec.send_recording_name(
        "/".join(str(meta[k]) for k in ("world", "scenario", "method", "seed") if k in meta) or "episode"
    )
    lines = [
        "| metric | value |",
        "| --- | --- |",
        *(f"| {k} | {v:.4g} |" for k, v in record.metrics.items()),
    ]
    config = "\n".join(f"- **{k}**: {meta[k]}" for k in ("world", "scenario", "method", "seed") if k in meta)
    document = f"## Episode\n\n{config}\n\n{record.num_steps} steps\n\n" + "\n".join(lines)
    rec.log("episode/summary", rr.TextDocument(document, media_type=rr.MediaType.MARKDOWN), static=True)


def _world(rec: rr.RecordingStream, record: EpisodeRecord) -> None:
    T = record.num_steps
    times = _times(record)
    xy, yaw = record.robot_pose[:, :2], record.robot_pose[:, 2]
    heading = np.stack([np.cos(yaw), np.sin(yaw)], -1) * (1.5 * record.robot_radius)
    rec.send_columns(
        "world/robot",
        indexes=times,
        columns=rr.Points2D.columns(
            positions=xy, radii=np.full(T, record.robot_radius), colors=np.tile(_rgba8(style.ROBOT), (T, 1))
        ),
    )
    rec.send_columns(
        "world/robot/heading",
        indexes=times,
        columns=rr.Arrows2D.columns(origins=xy, vectors=heading, colors=np.tile(_rgba8(style.ROBOT), (T, 1))),
    )

    # people: only the active slots; a step with nobody gets an empty batch, which clears the entity
    mask = record.people_mask
    counts = mask.sum(axis=1)
    person = np.nonzero(mask)[1]
    labels = np.array([f"person {i}" for i in range(mask.shape[1])], dtype=object)[person]
    rec.send_columns(
        "world/people",
        indexes=times,
        columns=rr.Points2D.columns(
            positions=record.people_pos[mask],
            radii=record.people_radius[person],
            colors=np.tile(_rgba8(style.PEOPLE), (len(person), 1)),
            labels=labels,
        ).partition(counts),
    )
    rec.send_columns(
        "world/people/velocity",
        indexes=times,
        columns=rr.Arrows2D.columns(
            origins=record.people_pos[mask], vectors=record.people_vel[mask]
        ).partition(counts),
    )

    # lidar: hit points in the world frame; beams without a return (>= max range, inf) are left out
    angles = record.lidar_angle_min + record.lidar_angle_increment * np.arange(record.lidar_ranges.shape[1])
    ranges = record.lidar_ranges.astype(np.float64)
    hit = np.isfinite(ranges) & (ranges < record.lidar_max_range)
    bearing = yaw[:, None] + angles[None, :]
    points = xy[:, None, :] + ranges[..., None] * np.stack([np.cos(bearing), np.sin(bearing)], -1)
    rec.send_columns(
        "world/lidar",
        indexes=times,
        columns=rr.Points2D.columns(
            positions=points[hit],
            radii=np.full(int(hit.sum()), 0.03),
            colors=np.tile(_rgba8(style.LIDAR), (int(hit.sum()), 1)),
        ).partition(hit.sum(axis=1)),
    )

    if record.candidates is not None:
        C = record.candidates.shape[1]
        colors = _rgba8(style.cost_colors(record.candidate_costs)).reshape(T * C, 4)
        rec.send_columns(
            "world/candidates",
            indexes=times,
            columns=rr.LineStrips2D.columns(
                strips=record.candidates.reshape(T * C, -1, 2), radii=np.full(T * C, 0.01), colors=colors
            ).partition(np.full(T, C)),
        )
    if record.waypoint is not None:
        rec.send_columns(
            "world/waypoint",
            indexes=times,
            columns=rr.Points2D.columns(
                positions=record.waypoint,
                radii=np.full(T, 0.1),
                colors=np.tile(_rgba8(style.WAYPOINT), (T, 1)),
            ),
        )


def _series(rec: rr.RecordingStream, record: EpisodeRecord) -> None:
    times = _times(record)
    total = np.sum(record.weights.astype(np.float64) * record.cost_terms, axis=1)
    series = {
        **{f"weights/{n}": record.weights[:, i] for i, n in enumerate(WEIGHT_NAMES)},
        **{f"costs/{n}": record.cost_terms[:, i] for i, n in enumerate(COST_NAMES)},
        "costs/J": total,
        **{f"reward/{n}": v for n, v in record.rewards.items()},
        "velocity/v": record.robot_vel[:, 0],
        "velocity/w": record.robot_vel[:, 1],
        "velocity/cmd_v": record.cmd[:, 0],
        "velocity/cmd_w": record.cmd[:, 1],
    }
    for path, values in series.items():
        rec.send_columns(path, indexes=times, columns=rr.Scalars.columns(scalars=values.astype(np.float64)))


def _events(rec: rr.RecordingStream, record: EpisodeRecord) -> None:
    if not record.events:
        return
    event_t = np.array([t for t, _ in record.events], dtype=np.float64)
    rows = np.minimum(np.searchsorted(record.t, event_t, side="left"), record.num_steps - 1)
    texts = [text for _, text in record.events]
    rec.send_columns(
        "events",
        indexes=[
            rr.TimeColumn("step", sequence=record.step[rows]),
            rr.TimeColumn("sim_time", duration=event_t),
        ],
        columns=rr.TextLog.columns(text=texts, level=[_LEVELS[style.event_level(t)] for t in texts]),
    )


def write_rrd(record: EpisodeRecord, path: str | Path) -> Path:
    """Write ``record`` to ``path`` (.rrd) with the default blueprint; returns the path."""
    path = Path(path)
    path.open("wb").close()  # a bad path fails here as a plain OSError, not as rerun's RuntimeError
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=f"{APPLICATION_ID}-{path.stem}")
    rec.set_log_time_enabled(False)  # wall-clock log time means nothing for a replayed simulation
    rec.save(path, default_blueprint=blueprint(record))
    _static(rec, record)
    _world(rec, record)
    _series(rec, record)
    _events(rec, record)
    rec.flush()
    rec.disconnect()
    return path


def mcap_to_rrd(mcap_path: str | Path, rrd_path: str | Path) -> Path:
    """Convert an sfw_rl MCAP recording (also a truncated one) to ``.rrd``."""
    return write_rrd(read_episode(mcap_path).record, rrd_path)
