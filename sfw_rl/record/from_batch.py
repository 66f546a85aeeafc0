"""Turn an evaluation's :class:`~sfw_rl.envs.rollout.EpisodeBatch` into recordings, one file per episode.

``run_episodes`` on an env built with ``trace=True`` (and ``trace_candidates=True`` for the candidate
fans) stacks every planner cycle of every row as ``[T, B, ...]`` tensors. This module cuts one row out of
that stack, keeps only the row's own snapshots (``EpisodeBatch.valid``), derives the event log from the
outcome flags and hands the recorders an :class:`EpisodeRecord`, so evaluation and training only call
:func:`write_batch` and never deal with recording formats.

Everything comes from the batch: its trace, its outcome flags and its scene (walls, radii, the LiDAR's
beams, names), so a batch can be recorded long after the env that produced it has moved on.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sfw_rl.planner.recovery import FAILED, RECOVERY, RETRY
from sfw_rl.record.episode import EpisodeRecord
from sfw_rl.record.mcap_writer import write_episode

if TYPE_CHECKING:  # only hints: importing sfw_rl.record (e.g. for the view CLI) must not pull in torch/torchrl
    from torch import Tensor

    from sfw_rl.envs.rollout import EpisodeBatch
    from sfw_rl.envs.trace import BatchScene, EpisodeTrace

MAX_CANDIDATES = 12
"""Candidates per planner cycle that :func:`write_batch` keeps by default (the cheapest ones)."""
_CIRCLE_SIDES = 24  # polygon edges per round obstacle: the recording format only knows wall segments
_CONTACT_SLACK = 1e-3  # m; absorbs float32 rounding when re-deriving the simulator's person contact


def _walls(scene: BatchScene) -> np.ndarray:
    """Wall segments [S, 4] plus each round obstacle as a polygon, so that both show up in the viewers."""
    segments = scene.walls.detach().cpu().numpy().astype(np.float64)
    circles = scene.circles.detach().cpu().numpy().astype(np.float64)
    if not len(circles):
        return segments
    a = np.linspace(0.0, 2.0 * math.pi, _CIRCLE_SIDES + 1)
    ring = circles[:, None, :2] + circles[:, None, 2:3] * np.stack([np.cos(a), np.sin(a)], -1)  # [K, n+1, 2]
    edges = np.concatenate([ring[:, :-1], ring[:, 1:]], -1).reshape(-1, 4)
    return np.concatenate([segments, edges])


def _safe(name: str) -> str:
    """A file-name-safe version of a world / scenario / method name."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", name).strip("-") or "unnamed"


def _events(
    tr: EpisodeTrace, i: int, n: int, robot_radius: float, person_margin: float,
    people_radius: np.ndarray, collision: bool, success: bool, timeout: bool, time_limit: float,
) -> list[tuple[float, str]]:
    """Events of row ``i`` (``n`` valid snapshots) from the outcome flags and the final snapshot.

    ``tr`` holds numpy arrays. The trace carries the wall flag but not the person flag, so the person that
    was hit is found the way the simulator found it: the gap at the last snapshot (the frozen state the
    episode ended in).
    """
    t = tr.t[:n, i]
    events: list[tuple[float, str]] = []
    wall = np.flatnonzero(tr.collided_wall[:n, i])
    if len(wall):
        events.append((float(t[wall[0]]), "collision with wall"))
    if collision:
        last = n - 1
        gap = np.linalg.norm(tr.people_pos[last, i] - tr.pose[last, i, None, :2], axis=-1)
        gap = gap - people_radius - robot_radius
        hit = tr.people_mask[last, i] & (gap < person_margin + _CONTACT_SLACK)
        events += [(float(t[last]), f"collision with person {j}") for j in np.flatnonzero(hit)]
    codes = tr.recovery_event[:n, i]  # nav2-style progress checker and recovery (sfw_rl.planner.recovery)
    count = 0
    for k in np.flatnonzero(codes):
        code = int(codes[k])
        if code == RECOVERY:
            count += 1
            events.append((float(t[k]), f"progress check failed: recovery {count} (stop, wait)"))
        elif code == RETRY:
            events.append((float(t[k]), f"recovery {count}: costmaps cleared, global path re-planned, retry"))
        elif code == FAILED:
            events.append((float(t[k]), f"navigation failed after {count} recoveries (robot stops)"))
    if success:
        events.append((float(t[n - 1]), "goal reached"))
    if timeout:
        events.append((float(t[n - 1]), f"timeout (time limit {time_limit:g} s)"))
    return sorted(events, key=lambda e: e[0])


def episode_records(
    batch: EpisodeBatch,
    methods: list[str] | None = None,
    metrics: dict[str, Tensor] | None = None,
    meta: dict[str, Any] | None = None,
    rows: list[int] | None = None,
    max_candidates: int | None = None,
) -> list[EpisodeRecord]:
    """One :class:`EpisodeRecord` per chosen row (default: all), holding only that row's valid steps.

    ``methods`` names the method of every batch row ([B] strings), ``metrics`` maps names to per-row
    tensors [B] (e.g. from :func:`sfw_rl.results.metrics.compute_metrics`), ``meta`` is the run's config as a
    nested dict; each record's ``meta`` holds it under ``config`` next to world, scenario, method and
    the batch ``row``. The outcome (success, collision, timeout, return, time) is always in the metrics.
    ``max_candidates`` keeps only the cheapest candidates of each step (rejected ones last), see
    :func:`write_batch`.
    """
    if batch.trace is None:
        raise ValueError("episode_records: the batch has no trace (build the env with trace=True)")
    b = int(batch.scenario.shape[0])
    rows = list(range(b)) if rows is None else list(rows)
    if methods is not None and len(methods) != b:
        raise ValueError(f"episode_records: methods has {len(methods)} entries, the batch {b} rows")
    for name, values in (metrics or {}).items():
        if tuple(values.shape) != (b,):
            raise ValueError(f"episode_records: metrics[{name!r}] has shape {tuple(values.shape)}, expected ({b},)")
    bad = [r for r in rows if not 0 <= r < b]
    if bad:
        raise ValueError(f"episode_records: row {bad[0]} is not in the batch (0..{b - 1})")
    if not rows:
        return []

    # one device->host copy of just the chosen rows; evaluation batches can be far wider than what is written
    sel = [int(r) for r in rows]
    tr = batch.trace.select(sel).map(lambda x: x.detach().cpu().numpy())  # copies: the edits below stay here
    lengths = batch.valid[:, sel].sum(0).tolist()  # valid snapshots form a prefix of each row
    if tr.candidates is not None:
        # the last snapshot is the final state, recorded after planning stopped: its zero candidates
        # would draw as a fan at the origin, so mark them rejected and collapse them onto the robot
        tr.candidate_costs[-1] = np.inf
        tr.candidates[-1] = tr.pose[-1, :, None, None, :2]
        if max_candidates is not None and max_candidates < tr.candidate_costs.shape[-1]:
            keep = np.argsort(tr.candidate_costs, axis=-1, kind="stable")[..., :max_candidates]
            tr.candidate_costs = np.take_along_axis(tr.candidate_costs, keep, -1)
            tr.candidates = np.take_along_axis(tr.candidates, keep[..., None, None], 2)
    outcome = {
        "success": batch.success, "collision": batch.collision, "timeout": batch.timeout,
        "episode_return": batch.episode_return, "episode_time": batch.time,
    }
    per_row = {k: v[sel].detach().cpu().double().numpy() for k, v in {**outcome, **(metrics or {})}.items()}
    scene = batch.scene
    people_radius = batch.people_radius[sel].detach().cpu().numpy()
    goal = batch.goal[sel].detach().cpu().numpy()
    time_limit = batch.time_limit[sel].detach().cpu().tolist()
    angles = scene.beam_angles.detach().cpu()
    walls = _walls(scene)

    records = []
    for i, row in enumerate(sel):
        n = int(lengths[i])
        cut = tr.map(lambda x: x[:n, i])  # noqa: B023 (used at once)
        flags = {k: bool(per_row[k][i]) for k in ("collision", "success", "timeout")}
        row_meta: dict[str, Any] = {"world": scene.world, "scenario": scene.scenario_names[int(batch.scenario[row])]}
        if methods is not None:
            row_meta["method"] = methods[row]
        row_meta["row"] = row
        if meta and "seed" in meta:  # the run's seed beside world, scenario and method (a viewer's title)
            row_meta["seed"] = meta["seed"]
        row_meta["config"] = dict(meta or {})
        records.append(EpisodeRecord(
            t=cut.t,
            step=np.arange(n),
            robot_pose=cut.pose,
            robot_vel=cut.vel,
            cmd=cut.cmd,
            people_pos=cut.people_pos,
            people_vel=cut.people_vel,
            people_mask=cut.people_mask,
            people_radius=people_radius[i],
            lidar_ranges=cut.lidar,
            lidar_angle_min=float(angles[0]),
            lidar_angle_increment=2.0 * math.pi / angles.shape[0],  # beams cover the full turn
            lidar_max_range=scene.lidar_max_range,
            weights=cut.weights,
            cost_terms=cut.costs,
            candidates=cut.candidates,
            candidate_costs=cut.candidate_costs,
            rewards=cut.rewards,
            walls=walls,
            global_path=batch.paths[row],
            goal=goal[i],
            robot_radius=scene.robot_radius,
            metrics={k: v[i] for k, v in per_row.items()},
            events=_events(tr, i, n, scene.robot_radius, scene.person_margin, people_radius[i],
                           time_limit=time_limit[i], **flags),
            meta=row_meta,
        ))
    return records


def recording_name(record: EpisodeRecord) -> str:
    """``<world>_<scenario>_<method>_<row>`` (no method part when none was given), file-name safe."""
    m = record.meta
    parts = [m["world"], m["scenario"], *([m["method"]] if "method" in m else []), str(m["row"])]
    return "_".join(_safe(str(p)) for p in parts)


def write_batch(
    batch: EpisodeBatch,
    out_dir: str | Path,
    mcap: bool = True,
    rrd: bool = False,
    max_episodes: int = 12,
    methods: list[str] | None = None,
    metrics: dict[str, Tensor] | None = None,
    meta: dict[str, Any] | None = None,
    rows: list[int] | None = None,
    max_candidates: int | None = MAX_CANDIDATES,
) -> list[Path]:
    """Write the first ``max_episodes`` rows (of ``rows`` if given) as ``<name>.mcap`` and/or ``<name>.rrd``.

    Names come from :func:`recording_name`. ``rows`` lets a caller spread the recordings over methods
    and scenarios instead of taking the leading rows. Returns the written paths, MCAP before RRD per
    episode. See :func:`episode_records` for ``methods``, ``metrics`` and ``meta``.

    Drawing the candidate fan is most of the cost of an MCAP step (each candidate is a line of its own
    in Foxglove's scene), so by default only the ``MAX_CANDIDATES`` cheapest candidates of each planner
    cycle are kept: the chosen one and its closest competitors, which is what explains a decision.
    ``max_candidates=None`` keeps the whole grid, rejected candidates included.
    """
    if not (mcap or rrd) or max_episodes <= 0:
        return []
    chosen = list(range(int(batch.scenario.shape[0]))) if rows is None else list(rows)
    records = episode_records(batch, methods, metrics, meta, chosen[:max_episodes], max_candidates)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if rrd:  # imported here: a process that only writes MCAP never pays for importing rerun
        from sfw_rl.record.rerun_writer import write_rrd
    paths: list[Path] = []
    for record in records:
        name = recording_name(record)
        if mcap:
            paths.append(write_episode(out / f"{name}.mcap", record))
        if rrd:
            paths.append(write_rrd(record, out / f"{name}.rrd"))
    return paths
