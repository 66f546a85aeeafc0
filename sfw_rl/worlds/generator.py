"""Training scenarios for the paper's first world, and the ``scenario`` config group that picks a run's set.

The paper trains on "a wide set of diverse episodes ... pedestrians passing, overtaking, and crossing in
narrow and open spaces" in its first world and tests on six fixed episodes there (ep01-ep06). The
:class:`ScenarioGenerator` makes that training set reproducible: it draws start/goal pairs from a roadmap of
the free space, plans the robot's global path with the simulator's own A*, and places people relative to
that path with the four patterns the paper names, timed against a robot driving the path at a nominal
speed so that each person actually meets the robot. Start/goal pairs close to a held-out test episode are
never produced, so the test episodes stay unseen.

Every scenario it returns passes :func:`validate_scenario`, which the tests also apply to the hand-made
episodes: starts, goals and people's routes lie in free space, the straight legs people walk between
waypoints never cross a wall, and a global path exists. Beyond validity, people must also be able to walk
their routes under the simulator's SFM, which stalls slow walkers at door jambs and keeps everyone 0.6-0.9
m off walls: routes turn only where there is room (``turn_clearance``), and walkers are fast enough for the
narrowest opening they pass (see ``_STALL_SPEED_AT``).
"""

from __future__ import annotations

import functools
import math
import multiprocessing as mp
import warnings
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from sfw_rl.sim.geometry import crosses_segments
from sfw_rl.sim.maps import WorldTensors, build_world_tensors
from sfw_rl.sim.path import GridPlanner, PathError
from sfw_rl.sim.world import (
    DEFAULT_ROBOT_RADIUS,
    PedestrianSpec,
    Randomisation,
    Scenario,
    World,
    load_world,
)

from .config import PATTERNS, GeneratorConfig, ScenarioConfig
from .crowd import CrowdGenerator
from .scenario_cache import cached_scenarios

# The paper's twelve test episodes: 1-6 in its training world, 7-12 in the unseen one.
PAPER_EPISODES: tuple[tuple[str, str], ...] = tuple(
    [("paper_train", f"ep{i:02d}") for i in range(1, 7)]
    + [("paper_test", f"ep{i:02d}") for i in range(7, 13)]
)
_PARALLEL_MIN = 200  # fewer are drawn in-process (the fork server takes ~5 s to start, each worker ~0.3 s)
_SAMPLE_STEP = 0.1  # metres between the points a straight leg is checked at (well under any clearance)
_GROUP_SPACING = 0.7  # centre distance of two people walking or standing side by side
# An SFM walker with the simulator's summed wall forces gets through an opening of half-width h (metres)
# only at a desired speed of at least about (1.0 - h) m/s: the jambs push back harder than a slow walker's
# goal force pulls (measured: a 1.4 m door needs 0.3 m/s, 1.5 m 0.25, 1.6 m 0.2, 1.8 m 0.1).
_STALL_SPEED_AT = 1.0
# The roadmap's all-pairs route table is n x n float64 and Floyd-Warshall takes O(n^3): 44 s at 2,852 nodes
# (a 32 x 24 m open hall at the default 0.5 m spacing) on the 2-core development machine, so ~1 h at 12,000,
# with two n x n arrays alive at a time (2.1 GB there). Past the first count the generator says what it
# costs; past the second it refuses.
_ROADMAP_WARN_NODES = 3000
_ROADMAP_MAX_NODES = 12000
_FLOYD_S_PER_NODE3 = 44.0 / 2852**3
NOMINAL_SPEED = 0.45  # m/s, the robot speed the hand-made episodes are timed for (the planner's v_max: 0.6)
NOMINAL_START_DELAY = 1.0  # s before the nominal robot gets going
_DRIVE_MARGIN = 1.25  # a generated time limit covers at least this times the nominal drive of its path


def nominal_drive_time(length: float) -> float:
    """Seconds a robot at the nominal speed takes for a path of ``length`` metres, its start included."""
    return NOMINAL_START_DELAY + length / NOMINAL_SPEED
_STALL_IGNORE_ENDS = 0.8  # metres at either end of a route where walls do not oppose the walk


# ------------------------------------------------------------------------------------------ geometry


class Polyline:
    """A path as points [N,2] with arc-length lookups (for placing people at distances along it)."""

    def __init__(self, points: np.ndarray):
        self.points = np.asarray(points, dtype=np.float64)
        seg = np.linalg.norm(np.diff(self.points, axis=0), axis=1)
        self.cum = np.concatenate(([0.0], np.cumsum(seg)))

    @property
    def length(self) -> float:
        return float(self.cum[-1])

    def at(self, s: float | np.ndarray) -> np.ndarray:
        """Points at arc lengths ``s`` (clamped to the path)."""
        s = np.minimum(np.maximum(s, 0.0), self.length)
        out = np.empty(np.shape(s) + (2,))
        out[..., 0] = np.interp(s, self.cum, self.points[:, 0])
        out[..., 1] = np.interp(s, self.cum, self.points[:, 1])
        return out

    def tangent(self, s: float, span: float = 0.3) -> np.ndarray:
        """Unit direction of the path around ``s`` (a chord over ``span`` smooths the grid's zigzag)."""
        d = self.at(min(s + span, self.length)) - self.at(max(s - span, 0.0))
        n = np.linalg.norm(d)
        return d / n if n > 1e-9 else np.array([1.0, 0.0])

    def between(self, s0: float, s1: float, step: float = 0.25) -> np.ndarray:
        """Points from arc length ``s0`` to ``s1`` (either order), ``step`` apart, both ends included."""
        n = max(2, int(math.ceil(abs(s1 - s0) / step)) + 1)
        return self.at(np.linspace(s0, s1, n))


@functools.lru_cache(maxsize=512)
def _unit_steps(n: int) -> np.ndarray:
    """``np.linspace(0, 1, n)`` as [1, n, 1], made once per ``n`` (read-only): the generator asks for the
    same few lengths tens of thousands of times, and ``linspace`` costs more than the arithmetic it feeds."""
    t = np.linspace(0.0, 1.0, n)[None, :, None]
    t.flags.writeable = False
    return t


def _norms(v: np.ndarray) -> np.ndarray:
    """Euclidean norms of the rows of ``v`` [..., 2]: ``np.linalg.norm(v, axis=-1)`` (the same sum of
    squares and square root, so the same doubles) without its wrapper's cost on tiny arrays."""
    return np.sqrt(np.add.reduce(v * v, axis=-1))


def _leg_samples(points: np.ndarray) -> np.ndarray:
    """Points every few centimetres along the straight legs between consecutive ``points`` [N,2]."""
    pts = np.asarray(points, dtype=np.float64)
    if len(pts) == 1:
        return pts
    a, b = pts[:-1], pts[1:]
    ab = b - a
    n = int(math.ceil(_norms(ab).max() / _SAMPLE_STEP)) + 1
    return (a[:, None] + _unit_steps(n) * ab[:, None]).reshape(-1, 2)


def legs_clear(world: World, points: np.ndarray, min_clear: float) -> bool:
    """Whether the straight legs between consecutive ``points`` [N,2] keep ``min_clear`` from every wall
    and obstacle, stay out of solid obstacles (circles and boxes: deep inside a large box the distance to
    its edges is large too) and stay inside the map (checked every few centimetres, so no wall can slip
    between)."""
    samples = _leg_samples(points)
    return bool(
        world.inside_bounds(samples).all()
        and not world.inside_solid(samples).any()
        and (world.clearance(samples) >= min_clear).all()
    )


class _FreeSpace:
    """Fast, conservative clearance from the world's distance field, for the generator's many trial checks.

    The field holds exact distances at cell centres; distance is 1-Lipschitz, so the value of a point's cell
    minus half the cell diagonal never overestimates its clearance: whatever passes here passes the exact
    check of :func:`validate_scenario` as well.
    """

    def __init__(self, wt: WorldTensors):
        field = wt.distance.detach().cpu().double().numpy()
        self.origin = np.asarray(wt.origin, dtype=np.float64)
        self.res = wt.resolution
        self.slack = wt.resolution * math.sqrt(0.5)
        # the conservative clearance of every cell, framed by one ring of -inf cells that every point off
        # the map is clipped onto: one lookup per call instead of a bounds test and a select
        self.padded = np.pad(field - self.slack, 1, constant_values=-np.inf)
        h, w = field.shape
        self.last = np.array([w + 1, h + 1])  # padded (column, row) of the far ring

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """Clearance at points [..., 2] (-inf off the map); called tens of thousands of times per hundred
        scenarios on a handful of points each, so it is a few whole-array operations."""
        cell = np.floor((np.asarray(xy, dtype=np.float64) - self.origin) / self.res).astype(np.int64)
        cell = np.minimum(np.maximum(cell + 1, 0), self.last)  # (np.clip's wrapper costs more than both)
        return self.padded[cell[..., 1], cell[..., 0]]

    def legs_clear(self, points: np.ndarray, min_clear: float) -> bool:
        return bool((self.clearance(_leg_samples(points)) >= min_clear).all())

    def extent(self, origin: np.ndarray, direction: np.ndarray, max_dist: float, min_clear: float) -> float:
        """How far one walks from ``origin`` along ``direction`` keeping ``min_clear`` (0 if not at all)."""
        d = np.arange(_SAMPLE_STEP, max_dist + 1e-9, _SAMPLE_STEP)
        bad = np.flatnonzero(self.clearance(origin + d[:, None] * direction) < min_clear)
        return float(max_dist if not len(bad) else (d[bad[0] - 1] if bad[0] > 0 else 0.0))


def _offset(points: np.ndarray, d: float) -> np.ndarray:
    """The polyline shifted ``d`` metres to its left (negative: right), vertex by vertex."""
    if d == 0.0 or len(points) < 2:
        return points.copy()
    tang = np.gradient(points, axis=0)
    tang /= np.maximum(np.linalg.norm(tang, axis=1, keepdims=True), 1e-9)
    return points + d * np.stack((-tang[:, 1], tang[:, 0]), -1)


def _simplify(free: _FreeSpace, dense: np.ndarray, leg_clear: float, turn_clear: float,
              max_leg: float = 2.5) -> np.ndarray | None:
    """Few waypoints along a dense polyline: from each kept point, the farthest one (within ``max_leg`` of
    arc, or twice that where nothing nearer qualifies) that a straight walk reaches with ``leg_clear`` and
    that has ``turn_clear`` itself (the last point only needs ``leg_clear``). None when there is none."""
    cum = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))))
    turnable = free.clearance(dense) >= turn_clear
    turnable[-1] = True
    keep = [0]
    i, last = 0, len(dense) - 1
    while i < last:
        for reach in (max_leg, 2.0 * max_leg):  # a longer leg where no point within max_leg has room
            end = max(i + 1, int(np.searchsorted(cum, cum[i] + reach, side="right")) - 1)
            cand = np.arange(i + 1, min(end, last) + 1)
            cand = cand[turnable[cand]]
            if not len(cand):
                continue
            if free.legs_clear(dense[[i, cand[-1]]], leg_clear):  # usually the farthest one will do
                j = int(cand[-1])
                break
            # all candidate legs from point i at once: [C, K, 2] samples
            t = np.linspace(0.0, 1.0, int(math.ceil(reach / _SAMPLE_STEP)) + 1)[None, :, None]
            ok = (free.clearance(dense[i] + t * (dense[cand] - dense[i])[:, None]) >= leg_clear).all(1)
            if ok.any():
                j = int(cand[np.flatnonzero(ok)[-1]])
                break
        else:
            return None
        keep.append(j)
        i = j
    return dense[keep]


# ------------------------------------------------------------------------------------------ validation


def holdout_conflict(start: Sequence[float], goal: Sequence[float], held: Sequence[Scenario],
                     tolerance: float) -> str | None:
    """Name of a held-out scenario whose start and goal (in either direction) both lie within
    ``tolerance`` of this pair, or None."""
    s, g = np.asarray(start[:2], dtype=np.float64), np.asarray(goal[:2], dtype=np.float64)
    for h in held:
        hs, hg = np.asarray(h.start[:2]), np.asarray(h.goal)
        same = np.linalg.norm(s - hs) < tolerance and np.linalg.norm(g - hg) < tolerance
        reverse = np.linalg.norm(s - hg) < tolerance and np.linalg.norm(g - hs) < tolerance
        if same or reverse:
            return h.name
    return None


def validate_scenario(world: World, scenario: Scenario, planner: GridPlanner,
                      robot_radius: float = DEFAULT_ROBOT_RADIUS, ped_clearance: float = 0.3,
                      goal_keepout: float = 1.0) -> list[str]:
    """Problems that would make a scenario unfair or physically wrong; empty when it is fine.

    Checks: robot start and goal inside the map with clearance above the robot radius; a global path
    exists and every pose keeps the robot radius from walls; every person's start and waypoints are in free
    space (``ped_clearance``) and the straight legs they walk (start -> waypoints, and back to the first
    waypoint when cyclic) cross no wall; nobody starts overlapping the robot; standing people and the last
    waypoint of non-cyclic walkers keep ``goal_keepout`` from the goal, so the goal stays reachable.
    """
    errors: list[str] = []
    start, goal = np.asarray(scenario.start[:2]), np.asarray(scenario.goal)
    for what, xy in (("start", start), ("goal", goal)):
        free = world.inside_bounds(xy) and not world.inside_solid(xy)
        if not free or world.clearance(xy) <= robot_radius:
            errors.append(f"robot {what} ({xy[0]:.2f}, {xy[1]:.2f}) is not in free space")
    try:
        path = planner.plan(start, goal)
        if world.clearance(path).min() < robot_radius:
            errors.append(f"global path comes within {world.clearance(path).min():.2f} m of a wall")
        length = Polyline(path).length
        drive = nominal_drive_time(length)
        if scenario.time_limit < drive:  # every method would time out, however it copes with the people
            errors.append(f"time_limit {scenario.time_limit:g} s is shorter than driving its global path "
                          f"({length:.1f} m at the nominal {NOMINAL_SPEED:g} m/s after {NOMINAL_START_DELAY:g} s: "
                          f"{drive:.0f} s)")
    except PathError as e:
        errors.append(str(e))
    for i, ped in enumerate(scenario.pedestrians):
        errors += [f"pedestrian {i}: {e}" for e in pedestrian_problems(world, ped, start, goal, robot_radius,
                                                                        ped_clearance, goal_keepout)]
    return errors


def pedestrian_problems(world: World, ped: PedestrianSpec, robot_start: np.ndarray, goal: np.ndarray,
                        robot_radius: float = DEFAULT_ROBOT_RADIUS, ped_clearance: float = 0.3,
                        goal_keepout: float = 1.0) -> list[str]:
    """The per-person part of :func:`validate_scenario` (the generator checks each person as it places it)."""
    errors: list[str] = []
    route = np.asarray([ped.start, *ped.waypoints], dtype=np.float64)
    if ped.cyclic and len(ped.waypoints) > 1:
        route = np.concatenate((route, route[1:2]))
    if not legs_clear(world, route, ped_clearance):
        errors.append(f"route leaves the free space (clearance < {ped_clearance} m)")
    if len(route) > 1:
        legs = torch.as_tensor(route)
        if crosses_segments(legs[:-1], legs[1:], torch.as_tensor(world.segments)).any():
            errors.append("route crosses a wall")
    if np.linalg.norm(route[0] - robot_start) < robot_radius + ped.radius + 0.2:
        errors.append("starts on top of the robot")
    rest = route[0] if ped.behaviour == "static" or not ped.waypoints else np.asarray(ped.waypoints[-1])
    if (ped.behaviour == "static" or not ped.cyclic) and np.linalg.norm(rest - goal) < goal_keepout:
        errors.append(f"ends up within {goal_keepout} m of the robot's goal")
    return errors


# ------------------------------------------------------------------------------------------ roadmap


@dataclass
class _Roadmap:
    """Grid nodes of the free space, their 8-neighbour edges and all-pairs shortest path lengths."""

    nodes: np.ndarray  # [N,2]
    neighbours: np.ndarray  # [N,8+] node indices, -1 where there is no edge (8 grid neighbours, then bridges)
    weights: np.ndarray  # [N,8+] edge lengths (inf where there is no edge)
    dist: np.ndarray  # [N,N] shortest path length over the roadmap
    cut_off: int = 0  # nodes of the other parts that are meant to be used (_build_roadmap): cut off by narrow openings

    def route(self, i: int, j: int) -> np.ndarray:
        """Nodes of a shortest path from ``i`` to ``j`` (descending the distance table)."""
        out = [i]
        while out[-1] != j:
            k = out[-1]
            nb = self.neighbours[k]
            via = self.weights[k] + np.where(nb >= 0, self.dist[nb, j], np.inf)
            out.append(int(self.neighbours[k, int(via.argmin())]))
        return self.nodes[out]


_VISIBILITY_CHUNK = 64  # nodes tested per point and round, nearest first
_BRIDGE_CHUNK = 20000  # candidate bridges whose samples are tested at once (~10 MB)


def near_visible_nodes(world: World, points: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """A marker for :func:`_build_roadmap`'s ``anchored``: each of ``points`` [A,2] marks the nearest node it
    sees without crossing a wall, however far (none if it sees none). Nodes are tested nearest first, a chunk
    at a time, so a point by a thin wall looks past the nodes behind it without testing every node."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    segments = torch.as_tensor(world.segments)

    def mark(nodes: np.ndarray) -> np.ndarray:
        marked = np.zeros(len(nodes), dtype=bool)
        if not len(points) or not len(nodes):
            return marked
        d = np.hypot(points[:, None, 0] - nodes[None, :, 0], points[:, None, 1] - nodes[None, :, 1])  # [A,N]
        order = np.argsort(d, axis=1, kind="stable")
        open_ = np.arange(len(points))  # points that have not found their node yet
        for lo in range(0, len(nodes), _VISIBILITY_CHUNK):
            near = order[open_, lo:lo + _VISIBILITY_CHUNK]  # [a,c], nearest first
            starts = np.repeat(points[open_, None], near.shape[1], 1)
            seen = ~crosses_segments(torch.as_tensor(starts), torch.as_tensor(nodes[near]), segments).numpy()
            found = seen.any(1)
            hits = near[found]
            marked[hits[np.arange(len(hits)), seen[found].argmax(1)]] = True
            open_ = open_[~found]
            if not len(open_):
                break
        return marked

    return mark


def scenario_anchors(world: World) -> Callable[[np.ndarray], np.ndarray]:
    """The nodes next to the robot's starts and goals of the world's own scenarios (see :func:`_build_roadmap`)."""
    points = [p for s in world.scenarios.values() for p in (s.start[:2], s.goal[:2])]
    return near_visible_nodes(world, np.asarray(points, dtype=np.float64))


def _roadmap_grid(world: World, spacing: float, clearance: float) -> tuple[np.ndarray, np.ndarray]:
    """The roadmap's candidate nodes, a ``spacing`` grid over the bounds [R,C,2], and which of them keep
    ``clearance`` from walls outside solid obstacles [R,C]."""
    x0, y0, x1, y1 = world.bounds
    gx, gy = np.meshgrid(np.arange(x0 + spacing / 2, x1, spacing), np.arange(y0 + spacing / 2, y1, spacing))
    grid = np.stack((gx, gy), -1)
    ok = (world.clearance(grid) >= clearance) & ~world.inside_solid(grid)
    ok &= world.inside_bounds(grid)
    return grid, ok


def coarse_enough_spacing(world: World, clearance: float, spacing: float = 0.5) -> float:
    """The finest spacing, from ``spacing`` up in 0.1 m steps, whose roadmap has at most the node count past
    which its all-pairs table costs minutes (for a roadmap whose density does not matter, such as the
    longest route of an imported map's placeholder scenario)."""
    while int(_roadmap_grid(world, spacing, clearance)[1].sum()) > _ROADMAP_WARN_NODES:
        spacing = round(spacing + 0.1, 1)
    return spacing


def _parts(neighbours: np.ndarray) -> np.ndarray:
    """Each node's connected part [N], labelled by its lowest node index (labels spread along edges, with
    pointer jumping, until they settle)."""
    labels = np.arange(len(neighbours))
    has = neighbours >= 0
    while True:
        spread = np.minimum(labels, np.where(has, labels[np.where(has, neighbours, 0)], labels[:, None]).min(1))
        spread = spread[spread]
        if np.array_equal(spread, labels):
            return labels
        labels = spread


def _bridge_parts(world: World, nodes: np.ndarray, index: np.ndarray, neighbours: np.ndarray,
                  weights: np.ndarray, spacing: float, clearance: float) -> tuple[np.ndarray, np.ndarray]:
    """Join parts of the grid roadmap that a straight edge keeping ``clearance`` joins: extra edge columns.

    Why: through an opening only a little wider than ``2 * clearance`` (a 1.4 m door at 0.6 m) only lines close
    to its centre keep the clearance, and the grid's 8-neighbour edges miss them unless a grid line happens to
    pass there; measured, a 1.4 m door split the roadmap at half of its positions on the grid, leaving rooms
    that generated scenarios never used. So nodes of different parts up to ``2 * clearance + 3 * spacing``
    apart (across a wall and its clearance on both sides, wherever the grid falls) are tested with the
    8-neighbour edges' own test. A roadmap in one part gets no column, and its table is what it was."""
    parts = _parts(neighbours)
    if (parts == parts[0]).all():
        return neighbours, weights
    reach = (2 * clearance + 3 * spacing) / spacing  # in grid steps (5.4 at the defaults: 2.7 m)
    cells = int(math.floor(reach + 1e-9))
    rows, cols = np.nonzero(index >= 0)
    pairs = []
    for dr in range(0, cells + 1):
        for dc in range(-cells, cells + 1):
            if (dr == 0 and dc <= 0) or max(abs(dr), abs(dc)) <= 1 or dr * dr + dc * dc > reach * reach + 1e-9:
                continue  # each pair once; the 8 neighbours have their own edges
            r2, c2 = rows + dr, cols + dc
            inside = (r2 < index.shape[0]) & (c2 >= 0) & (c2 < index.shape[1])
            a = index[rows[inside], cols[inside]]
            b = index[r2[inside], c2[inside]]
            keep = (b >= 0) & (parts[a] != parts[np.maximum(b, 0)])
            pairs.append(np.stack((a[keep], b[keep]), 1))
    pairs = np.concatenate(pairs) if pairs else np.zeros((0, 2), dtype=np.int64)
    if not len(pairs):
        return neighbours, weights
    a, b = pairs[:, 0], pairs[:, 1]
    length = np.hypot(*(nodes[b] - nodes[a]).T)
    t = np.linspace(0.0, 1.0, int(math.ceil(length.max() / _SAMPLE_STEP)) + 1)[None, :, None]
    clear = np.zeros(len(a), dtype=bool)
    for lo in range(0, len(a), _BRIDGE_CHUNK):  # [chunk, K, 2] samples at a time
        ca, cb = a[lo:lo + _BRIDGE_CHUNK], b[lo:lo + _BRIDGE_CHUNK]
        samples = nodes[ca][:, None] + t * (nodes[cb] - nodes[ca])[:, None]
        clear[lo:lo + _BRIDGE_CHUNK] = ((world.clearance(samples) >= clearance).all(1)
                                       & ~world.inside_solid(samples).any(1))
    a, b, length = a[clear], b[clear], length[clear]
    if not len(a):
        return neighbours, weights
    ends = np.concatenate((a, b))  # each bridge from both of its ends
    others = np.concatenate((b, a))
    lengths = np.concatenate((length, length))
    order = np.argsort(ends, kind="stable")
    ends, others, lengths = ends[order], others[order], lengths[order]
    slot = np.arange(len(ends)) - np.searchsorted(ends, ends)  # the bridge's column among its node's bridges
    extra = int(slot.max()) + 1
    more = -np.ones((len(nodes), extra), dtype=np.int64)
    more_w = np.full((len(nodes), extra), np.inf)
    more[ends, slot], more_w[ends, slot] = others, lengths
    return np.concatenate((neighbours, more), 1), np.concatenate((weights, more_w), 1)


def _build_roadmap(world: World, spacing: float, clearance: float,
                   anchored: Callable[[np.ndarray], np.ndarray] | None = None) -> _Roadmap:
    """Nodes and straight edges that keep ``clearance`` from walls, outside solid obstacles; the largest
    connected part (inside a large box, which is not free space, would otherwise be the largest).

    ``anchored`` marks the nodes [N,2] -> bool [N] that lie where the world is meant to be used (the
    generator: next to its own scenarios' starts and goals; an imported map: on its free cells); then the part
    kept is the one with the most marked nodes (the larger on a tie). Walls alone do not say which side of
    them is the building: the space between a closed outer wall and the bounds, or the unknown cells around
    an imported map, is free to the roadmap, and it can be the largest part. ``cut_off`` counts the nodes of
    the other parts that hold a marked node (all other parts without ``anchored``, or when nothing is marked).

    One all-pairs table (Floyd-Warshall over the kept part, once per world) preselects goals whose path
    length is in range before the costlier A* confirms the pair, and gives walking routes for people beyond
    the robot's goal or behind its start, at no cost per scenario.
    """
    grid, ok = _roadmap_grid(world, spacing, clearance)
    n = int(ok.sum())
    if n == 0:
        raise ValueError(f"{world.name}: too little free space for a roadmap (no point keeps {clearance:g} m from "
                         "walls: scenario.generator.node_clearance)")
    if n > _ROADMAP_MAX_NODES:  # refused before the edges, whose clearance samples grow with n too
        raise ValueError(f"{world.name}: the scenario generator's roadmap would have {_table_cost(n, spacing)}")
    index = -np.ones(ok.shape, dtype=np.int64)
    index[ok] = np.arange(n)
    nodes = grid[ok]
    neighbours = -np.ones((n, 8), dtype=np.int64)
    weights = np.full((n, 8), np.inf)
    rows, cols = np.nonzero(ok)
    for slot, (dr, dc) in enumerate(((0, 1), (1, 0), (1, 1), (1, -1))):
        r2, c2 = rows + dr, cols + dc
        inside = (r2 < ok.shape[0]) & (c2 >= 0) & (c2 < ok.shape[1])
        a = index[rows[inside], cols[inside]]
        b = index[r2[inside], c2[inside]]
        a, b = a[b >= 0], b[b >= 0]
        # every edge's samples at once: [E, K, 2]
        t = np.linspace(0.0, 1.0, int(math.ceil(spacing * math.sqrt(2) / _SAMPLE_STEP)) + 1)[None, :, None]
        samples = nodes[a][:, None] + t * (nodes[b] - nodes[a])[:, None]
        clear = (world.clearance(samples) >= clearance).all(1)
        clear &= ~world.inside_solid(samples).any(1)
        a, b = a[clear], b[clear]
        length = float(np.hypot(dr, dc) * spacing)
        neighbours[a, slot], weights[a, slot] = b, length
        neighbours[b, slot + 4], weights[b, slot + 4] = a, length
    neighbours, weights = _bridge_parts(world, nodes, index, neighbours, weights, spacing, clearance)
    # keep one connected part (nodes in closed-off pockets are unreachable): the largest, or the one with the
    # most marked nodes
    part = _parts(neighbours)  # each node's part, labelled by its lowest node index
    score = np.bincount(part, minlength=n)[part]  # the part's size, per node
    held = np.ones(n, dtype=bool)  # nodes whose part holds a marked node
    if anchored is not None:
        marked = anchored(nodes)
        if marked.any():
            votes = np.bincount(part[marked], minlength=n)[part]
            held = votes > 0
            score = votes * (n + 1) + score
    keep = np.flatnonzero(part == part[int(score.argmax())])
    m = len(keep)
    if m > _ROADMAP_WARN_NODES:
        warnings.warn(f"{world.name}: the scenario generator's roadmap has {_table_cost(m, spacing)} (once per "
                      "world and process; a generated set is then kept on disk)", RuntimeWarning, stacklevel=3)
    remap = -np.ones(n + 1, dtype=np.int64)  # index -1 (no edge) maps to remap[-1] = -1
    remap[keep] = np.arange(m)
    sub = remap[neighbours[keep]]  # every edge of a kept node leads to a kept node: the part is closed
    sub_weights = np.where(sub >= 0, weights[keep], np.inf)
    # Floyd-Warshall over the kept part only: the table of the whole roadmap restricted to it, bit for bit
    # (a node of another part adds inf to every route of this one), at the part's cost instead of the whole's
    dist = np.full((m, m), np.inf)
    np.fill_diagonal(dist, 0.0)
    has = sub >= 0
    dist[np.nonzero(has)[0], sub[has]] = sub_weights[has]
    for k in range(m):
        np.minimum(dist, dist[:, k, None] + dist[k], out=dist)
    return _Roadmap(nodes[keep], sub, sub_weights, dist, cut_off=int(held.sum()) - m)


def _table_cost(n: int, spacing: float) -> str:
    """What an ``n``-node all-pairs route table costs here, and the spacing that brings it to the warning's count."""
    minutes = _FLOYD_S_PER_NODE3 * n**3 / 60
    fewer = math.ceil(10 * spacing * math.sqrt(n / _ROADMAP_WARN_NODES)) / 10  # about the warning's count
    return (f"{n:,} nodes: its all-pairs route table needs {2 * n * n * 8 / 2**30:.1f} GB while it is built and "
            f"~{minutes:,.0f} min here; scenario.generator.node_spacing={fewer:g} (now {spacing:g} m) brings it "
            f"to about {_ROADMAP_WARN_NODES:,}")


# ------------------------------------------------------------------------------------------ generator


class ScenarioGenerator:
    """Random, valid, reproducible training scenarios in one world (see the module docstring).

    ``sample(n, seed)`` is deterministic: scenario ``i`` depends only on ``(seed, i)``, so a longer draw
    extends a shorter one. Turn the result into a scenario bank with
    ``Simulator(world, scenarios=generator.sample(n, seed))``.
    """

    def __init__(self, world: World, cfg: GeneratorConfig | None = None,
                 robot_radius: float = DEFAULT_ROBOT_RADIUS, planner: GridPlanner | None = None):
        self.world = world
        self.cfg = cfg or GeneratorConfig()
        self.cfg.validate()
        self.robot_radius = robot_radius
        wt = build_world_tensors(world)
        self.free = _FreeSpace(wt)
        self.planner = planner or GridPlanner(wt, robot_radius, self.cfg.planner_resolution)
        key = ("roadmap", self.cfg.node_spacing, self.cfg.node_clearance)
        if key not in world._cache:
            world._cache[key] = _build_roadmap(world, self.cfg.node_spacing, self.cfg.node_clearance,
                                               scenario_anchors(world))
        self.roadmap: _Roadmap = world._cache[key]
        if len(self.roadmap.nodes) < 2:
            raise ValueError(f"{world.name}: too little free space for a roadmap")
        longest = float(self.roadmap.dist[np.isfinite(self.roadmap.dist)].max())
        if longest < self.cfg.min_path_length:  # no start-goal pair can be drawn: say so now, and why
            raise ValueError(f"{world.name}: its longest roadmap route is {longest:.1f} m, shorter than "
                             f"scenario.generator.min_path_length={self.cfg.min_path_length:g}; lower it, or "
                             f"widen the passages (the roadmap keeps {self.cfg.node_clearance:g} m from walls: "
                             "scenario.generator.node_clearance)")
        unknown = [h for h in self.cfg.holdout if h not in world.scenarios]
        if unknown:
            raise ValueError(f"scenario.generator.holdout: {world.name} has no scenario {unknown[0]!r}")
        self.held = [world.scenarios[h] for h in self.cfg.holdout]
        rz = self.cfg.randomisation
        # the jitter applied at every reset may move a pair closer to a held-out one: widen the margin by it
        self.holdout_margin = self.cfg.holdout_tolerance + math.sqrt(2.0) * max(rz.start_jitter,
                                                                                 rz.goal_jitter)
        self.randomisation = Randomisation(
            rz.start_jitter, rz.start_yaw_jitter, rz.goal_jitter, rz.ped_jitter,
            (float(rz.speed_scale[0]), float(rz.speed_scale[1])), rz.delay_jitter,
        )
        weights = np.array([getattr(self.cfg.patterns, p) for p in PATTERNS], dtype=np.float64)
        self.weights = weights / weights.sum() if weights.sum() > 0 else weights

    # -------------------------------------------------------------- public

    def sample(self, n: int, seed: int = 0, processes: int = 1) -> list[Scenario]:
        """Scenarios ``0 .. n-1`` of ``seed``. With ``processes`` > 1 (and at least ``_PARALLEL_MIN``
        scenarios) worker processes draw interleaved shares of the indices; as each scenario depends only on
        ``(seed, i)``, the list is the same as drawn here (tested). 1000 scenarios take ~40 s of one core
        on this project's slower VMs, which a training would otherwise spend with its other core idle."""
        if processes <= 1 or n < _PARALLEL_MIN or mp.current_process().daemon:  # a daemon has no children
            return [self._one(seed, i) for i in range(n)]
        from sfw_rl.runs.workers import worker_context  # the project's fork server: no re-import per worker

        shares = [range(k, n, processes) for k in range(processes)]
        with ProcessPoolExecutor(processes, mp_context=worker_context(), initializer=_adopt_generator,
                                 initargs=(self,)) as pool:
            drawn = list(pool.map(_draw_share, [seed] * processes, shares))
        out: list[Scenario | None] = [None] * n
        for share, scenarios in zip(shares, drawn, strict=True):
            for i, scenario in zip(share, scenarios, strict=True):
                out[i] = scenario
        return out  # type: ignore[return-value]

    def robot_time(self, s: float | np.ndarray) -> float | np.ndarray:
        """When the nominal robot reaches arc length ``s`` of its path (the clock people are timed on)."""
        return self.cfg.robot_start_delay + np.asarray(s) / self.cfg.robot_speed

    # -------------------------------------------------------------- one scenario

    def _one(self, seed: int, i: int) -> Scenario:
        rng = np.random.default_rng([seed, i])
        for _ in range(self.cfg.max_attempts):
            drawn = self._start_goal(rng)
            if drawn is None:
                continue
            start, goal, path = drawn
            scenario = self._populate(rng, f"gen{seed}_{i:04d}", start, goal, path)
            if not validate_scenario(self.world, scenario, self.planner, self.robot_radius,
                                     self.cfg.ped_clearance):
                return scenario
        raise ValueError(f"{self.world.name}: no valid scenario after {self.cfg.max_attempts} attempts "
                         f"(seed {seed}, index {i}); widen scenario.generator's ranges")

    def _free_point(self, rng: np.random.Generator, node: int) -> np.ndarray:
        """A roadmap node moved randomly within its grid cell when that keeps the clearance."""
        p = self.roadmap.nodes[node] + rng.uniform(-0.5, 0.5, 2) * self.cfg.node_spacing
        return p if self.free.clearance(p) >= self.cfg.node_clearance else self.roadmap.nodes[node].copy()

    def _start_goal(self, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, Polyline] | None:
        cfg, rm = self.cfg, self.roadmap
        i = int(rng.integers(len(rm.nodes)))
        d = rm.dist[i]
        cand = np.flatnonzero((d >= cfg.min_path_length) & (d <= cfg.max_path_length))
        if not len(cand):
            return None
        start, goal = self._free_point(rng, i), self._free_point(rng, int(rng.choice(cand)))
        if holdout_conflict(start, goal, self.held, self.holdout_margin):
            return None
        try:
            path = Polyline(self.planner.plan(start, goal))
        except PathError:
            return None
        if not cfg.min_path_length <= path.length <= cfg.max_path_length:
            return None
        return start, goal, path

    def _populate(self, rng: np.random.Generator, name: str, start: np.ndarray, goal: np.ndarray,
                  path: Polyline) -> Scenario:
        cfg = self.cfg
        heading = path.tangent(0.0, 0.5)
        yaw = math.atan2(heading[1], heading[0]) + rng.uniform(-cfg.start_yaw_offset, cfg.start_yaw_offset)
        yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        want = int(rng.integers(cfg.min_people, cfg.max_people + 1))
        people: list[PedestrianSpec] = []
        counts = dict.fromkeys(PATTERNS, 0)
        group = 0
        # each draw picks a pattern by weight and gets a few tries at it; a draw whose pattern does not fit
        # this path (too short to overtake on, no room to cross) is dropped, not replaced by one that always
        # fits, so the mix follows the weights; up to twice as many draws as wanted people
        for _ in range(2 * want):
            if len(people) >= want:
                break
            pattern = PATTERNS[int(rng.choice(len(PATTERNS), p=self.weights))]
            place = getattr(self, f"_{pattern}")
            tries = (place(rng, start, goal, path) for _ in range(4))
            placed = next((p for p in tries if p is not None), None)
            if placed is None:
                continue
            pair = want - len(people) >= 2 and rng.random() < cfg.group_probability
            members = [placed]
            if pair:
                mate = self._companion(placed, rng, pattern)
                if mate is not None:
                    members.append(mate)
            if not all(self._apart(m, people, start, goal) for m in members):
                continue
            if pattern == "standing":
                standing = [p.start for p in people + members if p.behaviour == "static"]
                if not self._passable(path, np.asarray(standing)):
                    continue
            if len(members) == 2:
                group += 1
                members = [replace(m, group=group) for m in members]
            people.extend(members)
            counts[pattern] += len(members)
        mix = ", ".join(f"{counts[p]} {p}" for p in PATTERNS if counts[p]) or "no people"
        return Scenario(
            name=name,
            description=f"Generated: {path.length:.1f} m path, {mix}.",
            start=(float(start[0]), float(start[1]), float(yaw)),
            goal=(float(goal[0]), float(goal[1])),
            pedestrians=tuple(people),
            randomisation=self.randomisation,
            # capped at time_limit_max, but never below a margin over the nominal drive (validate_scenario's
            # floor): with the defaults that binds only on paths over ~30 m, where the cap would time every
            # method out
            time_limit=float(max(min(cfg.time_limit_max, cfg.time_limit_base + path.length / cfg.time_limit_speed),
                                 math.ceil(nominal_drive_time(_DRIVE_MARGIN * path.length)))),
        )

    def _apart(self, ped: PedestrianSpec, others: list[PedestrianSpec], robot_start: np.ndarray,
               goal: np.ndarray) -> bool:
        """People must not start inside each other or the robot, nor end up on the goal (the other rules
        of :func:`pedestrian_problems` hold by construction: every leg was checked as it was made)."""
        p = np.asarray(ped.start)
        if np.linalg.norm(p - robot_start) < self.robot_radius + ped.radius + 0.3:
            return False
        rest = p if not ped.waypoints else np.asarray(ped.waypoints[-1])
        if np.linalg.norm(rest - goal) < 1.0:
            return False
        return all(np.linalg.norm(p - np.asarray(o.start)) >= ped.radius + o.radius + 0.1 for o in others)

    def _walker(self, dense: np.ndarray, offsets: Sequence[float], speed: float,
                delay: float) -> PedestrianSpec | None:
        """A non-cyclic walker along a dense route shifted sideways by the first of ``offsets`` that gives
        a walkable route (simplified to few straight legs)."""
        cfg = self.cfg
        for d in offsets:
            wps = _simplify(self.free, _offset(dense, d), cfg.ped_clearance, cfg.turn_clearance)
            if wps is not None and len(wps) >= 2 and self._walkable(wps, speed):
                return PedestrianSpec(start=_xy(wps[0]), waypoints=tuple(_xy(w) for w in wps[1:]),
                                      cyclic=False, speed=float(speed), radius=cfg.ped_radius,
                                      delay=float(max(0.0, delay)))
        return None

    def _walkable(self, route: np.ndarray, speed: float) -> bool:
        """Whether an SFM walker gets along ``route`` [N,2] without stalling: clear legs, turning points it
        can reach despite the walls' push, and fast enough for the narrowest opening on the way (even at
        the lowest speed the reset's speed scale may give it)."""
        cfg = self.cfg
        if not self.free.legs_clear(route, cfg.ped_clearance):
            return False
        if len(route) > 2 and (self.free.clearance(route[1:-1]) < cfg.turn_clearance).any():
            return False
        samples = _leg_samples(route)
        along = np.concatenate(([0.0], np.cumsum(np.linalg.norm(np.diff(samples, axis=0), axis=1))))
        inner = (along > _STALL_IGNORE_ENDS) & (along < along[-1] - _STALL_IGNORE_ENDS)
        if not inner.any():
            return True
        # the reset's jitter may move a waypoint, and with it the leg, this much closer to a wall
        narrowest = float(self.free.clearance(samples[inner]).min())
        narrowest -= math.sqrt(2.0) * cfg.randomisation.ped_jitter
        return speed * cfg.randomisation.speed_scale[0] >= _STALL_SPEED_AT - narrowest

    def _extension(self, rng: np.random.Generator, point: np.ndarray,
                   direction: np.ndarray) -> np.ndarray | None:
        """A roadmap walk of 2-5 m from ``point`` that heads on along ``direction`` (where people come from
        beyond the goal, or go on to behind the start), or None in a dead end."""
        rm = self.roadmap
        near = np.linalg.norm(rm.nodes - point, axis=1)
        k = int(near.argmin())
        if not self.free.legs_clear(np.stack((point, rm.nodes[k])), self.cfg.ped_clearance):
            return None
        away = (rm.nodes - point) @ direction
        cand = np.flatnonzero((rm.dist[k] >= 2.0) & (rm.dist[k] <= 5.0) & (away >= 0.3 * near))
        if not len(cand):
            return None
        nodes = rm.route(k, int(rng.choice(cand)))
        return np.concatenate((point[None], nodes[1:] if np.allclose(nodes[0], point) else nodes))

    # -------------------------------------------------------------- patterns

    def _passing(self, rng, start, goal, path: Polyline) -> PedestrianSpec | None:
        """Walks the path backwards from ahead (or from beyond the goal) and meets the robot at ``s_m``."""
        cfg = self.cfg
        ahead = self._extension(rng, goal, path.tangent(path.length))
        full = Polyline(np.concatenate((path.points, ahead[1:])) if ahead is not None else path.points)
        s_m = rng.uniform(0.3, 0.8) * path.length
        v = rng.uniform(*cfg.walk_speed)
        t_m = float(self.robot_time(s_m))
        s_p = min(full.length, s_m + v * t_m)
        if s_p < 2.5:
            return None
        dense = full.between(s_p, 0.0)
        behind = self._extension(rng, start, -path.tangent(0.0))
        if behind is not None:
            dense = np.concatenate((dense, behind[1:]))
        d = rng.uniform(-cfg.lateral_offset, cfg.lateral_offset)
        return self._walker(dense, (d, d / 2, 0.0), v, t_m - (s_p - s_m) / v)

    def _overtaking(self, rng, start, goal, path: Polyline) -> PedestrianSpec | None:
        """Walks ahead of the robot in its direction, slower, so the robot catches up before the goal; goes
        on beyond the goal (never stops on it), so a dead-end goal rules this pattern out."""
        cfg = self.cfg
        # the robot must catch up 1.5 m before its goal: s0 + v * t_catch <= length - 1.5, with
        # t_catch = (s0 + robot_speed * start_delay) / (robot_speed - v); first the largest head start
        # that allows for the slowest walker, then the fastest walker for the head start drawn
        vr, lead = cfg.robot_speed, cfg.robot_speed * cfg.robot_start_delay
        k = cfg.slow_speed[0] / (vr - cfg.slow_speed[0])
        s0_max = min(cfg.overtake_gap[1], (path.length - 1.5 - k * lead) / (1.0 + k))
        if s0_max < cfg.overtake_gap[0]:
            return None
        s0 = rng.uniform(cfg.overtake_gap[0], s0_max)
        room = path.length - 1.5 - s0
        v = rng.uniform(cfg.slow_speed[0], min(cfg.slow_speed[1], vr * room / (room + s0 + lead)))
        ahead = self._extension(rng, goal, path.tangent(path.length))
        if ahead is None:
            return None
        dense = np.concatenate((path.between(s0, path.length), ahead[1:]))
        d = rng.uniform(-cfg.lateral_offset, cfg.lateral_offset)
        return self._walker(dense, (d, d / 2, 0.0), v, 0.0)

    def _crossing(self, rng, start, goal, path: Polyline) -> PedestrianSpec | None:
        """Crosses the path ahead, perpendicular to it, where there is room on both sides (a junction or
        open space), reaching the path when the robot does."""
        cfg = self.cfg
        for s_x in rng.uniform(0.25, 0.8, 4) * path.length:
            c, t = path.at(s_x), path.tangent(s_x)
            n = np.array([-t[1], t[0]]) * rng.choice((-1.0, 1.0))
            # through open space: the whole crossing keeps turn_clearance, so it never squeezes past a
            # door jamb (where walkers stall) and both its ends are reachable
            back = self.free.extent(c, -n, cfg.crossing_max_extent, cfg.turn_clearance)
            front = self.free.extent(c, n, cfg.crossing_max_extent, cfg.turn_clearance)
            if min(back, front) < cfg.crossing_min_extent:
                continue
            v = rng.uniform(*cfg.walk_speed)
            t_x = float(self.robot_time(s_x))
            a = min(back, v * t_x)  # start no earlier than needed to arrive with the robot
            if a < cfg.crossing_min_extent or not self._walkable(np.stack((c - a * n, c + front * n)), v):
                continue
            return PedestrianSpec(start=_xy(c - a * n), waypoints=(_xy(c + front * n),), cyclic=False,
                                  speed=float(v), radius=cfg.ped_radius, delay=float(t_x - a / v))
        return None

    def _standing(self, rng, start, goal, path: Polyline) -> PedestrianSpec | None:
        """Stands still on or beside the path (whether the robot can still get past is checked with
        everyone standing, in :meth:`_passable`)."""
        cfg = self.cfg
        lo, hi = max(1.5, 0.3 * path.length), min(path.length - 1.5, 0.85 * path.length)
        if lo >= hi:
            return None
        s = rng.uniform(lo, hi)
        c, t = path.at(s), path.tangent(s)
        p = c + rng.uniform(-cfg.standing_offset, cfg.standing_offset) * np.array([-t[1], t[0]])
        if self.free.clearance(p) < cfg.ped_clearance:
            return None
        return PedestrianSpec(start=_xy(p), waypoints=(), behaviour="static", radius=cfg.ped_radius)

    def _passable(self, path: Polyline, standing: np.ndarray) -> bool:
        """Whether the robot still gets along its path past everyone standing (points [M,2]).

        On each line across the path near a standing person, the robot's centre needs a stretch that keeps
        its radius from walls and radius + person radius from people, ``pass_gap - 2 * robot radius`` long
        (a ``pass_gap`` wide gap between bodies and walls); a door or a pair can close every such stretch.
        """
        cfg, rr = self.cfg, self.robot_radius
        reach = rr + cfg.ped_radius
        s = np.arange(0.0, path.length, 0.2)
        q = path.at(s)
        near = np.flatnonzero((np.linalg.norm(q[:, None] - standing[None], axis=-1) < reach + 0.5).any(1))
        for k in near:
            t = path.tangent(float(s[k]))
            n = np.array([-t[1], t[0]])
            lo = -self.free.extent(q[k], -n, 3.0, rr)
            hi = self.free.extent(q[k], n, 3.0, rr)
            rel = standing - q[k]
            along, across = rel @ t, rel @ n
            hit = np.abs(along) < reach
            half = np.sqrt(reach**2 - along[hit] ** 2)
            blocked = sorted(zip(across[hit] - half, across[hit] + half, strict=True))
            edge, best = lo, 0.0
            for b0, b1 in blocked:
                best = max(best, min(b0, hi) - edge)
                edge = max(edge, b1)
            best = max(best, hi - edge)
            if best < cfg.pass_gap - 2.0 * rr:
                return False
        return True

    def _companion(self, ped: PedestrianSpec, rng: np.random.Generator,
                   pattern: str) -> PedestrianSpec | None:
        """A second person side by side with ``ped``: shifted across its walking direction (or, when
        standing, beside it), same speed and timing."""
        if pattern == "standing":
            p = np.asarray(ped.start)
            for ang in rng.permutation(8) * (math.pi / 4):
                q = p + _GROUP_SPACING * np.array([math.cos(ang), math.sin(ang)])
                if self.free.clearance(q) >= self.cfg.ped_clearance:
                    return PedestrianSpec(start=_xy(q), waypoints=(), behaviour="static", radius=ped.radius)
            return None
        route = np.asarray([ped.start, *ped.waypoints])
        side = rng.choice((-1.0, 1.0))
        for shifted in (_offset(route, side * _GROUP_SPACING), _offset(route, -side * _GROUP_SPACING)):
            if self._walkable(shifted, ped.speed):
                return PedestrianSpec(start=_xy(shifted[0]), waypoints=tuple(_xy(w) for w in shifted[1:]),
                                      cyclic=False, speed=ped.speed, radius=ped.radius, delay=ped.delay)
        return None


_WORKER_GENERATOR: ScenarioGenerator | None = None


def _adopt_generator(generator: ScenarioGenerator) -> None:
    """Worker initializer of :meth:`ScenarioGenerator.sample`: the generator (~3 MB pickled) is sent once
    per worker, not once per share."""
    global _WORKER_GENERATOR
    _WORKER_GENERATOR = generator


def _draw_share(seed: int, indices: range) -> list[Scenario]:
    assert _WORKER_GENERATOR is not None
    return [_WORKER_GENERATOR._one(seed, i) for i in indices]


def _xy(p: np.ndarray) -> tuple[float, float]:
    return (round(float(p[0]), 3), round(float(p[1]), 3))


# ------------------------------------------------------------------------------------------ config group


def scenario_config(cfg: ScenarioConfig | DictConfig | dict[str, Any]) -> ScenarioConfig:
    """The typed config from a Hydra node or a plain mapping (unknown keys fail with their name)."""
    if isinstance(cfg, ScenarioConfig):
        return cfg
    return OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(ScenarioConfig), cfg))  # type: ignore[return-value]


# world name -> the file :func:`resolve_scenarios` loaded it from in this process, so that whoever reports on
# a run later (the evaluation's trajectory plots) finds a world given by path, not only those in worlds/
_WORLD_FILES: dict[str, Any] = {}


def _load(name_or_path: str, robot_radius: float) -> World:
    world = load_world(name_or_path, robot_radius)
    if world.path is not None:
        _WORLD_FILES[world.name] = world.path
    return world


def world_file(name: str) -> Any:
    """Where the world called ``name`` came from (a path, for one that :func:`resolve_scenarios` loaded from
    a file), else ``name`` itself; ``load_world(world_file(name))`` loads it again either way."""
    return _WORLD_FILES.get(name, name)


SPLIT_SHARE = 0.9  # below this share of the free space its scenarios use, a split roadmap is reported


def split_roadmap_problems(gen: ScenarioGenerator) -> list[str]:
    """A roadmap that openings too narrow for its clearance part from free space the world's own scenarios
    use: generated scenarios (``scenario=layout``) then never pass those openings."""
    rm, cfg = gen.roadmap, gen.cfg
    share = len(rm.nodes) / (len(rm.nodes) + rm.cut_off)
    if share >= SPLIT_SHARE:
        return []
    return [f"scenario generator: draws in {100 * share:.0f}% of the free space the world's scenarios use: "
            f"its roadmap does not join the rest, through openings narrower than {2 * cfg.node_clearance:g} m "
            f"(2 x scenario.generator.node_clearance; a lower one, above the robot radius of {gen.robot_radius:g} "
            f"m, joins narrower ones) or because the scenarios lie in separate areas"]


def resolve_scenarios(cfg: ScenarioConfig | DictConfig | dict[str, Any],
                      robot_radius: float = DEFAULT_ROBOT_RADIUS, processes: int = 1,
                      notes: list[str] | None = None) -> list[tuple[World, list[Scenario]]]:
    """The scenario set a ``scenario`` config names, grouped by world (one simulator per world).
    ``processes``: how many processes may generate a set that is not on disk yet (:meth:`ScenarioGenerator.sample`).
    ``notes``: receives what is off with a generated set (:func:`split_roadmap_problems`, one line each, naming
    the world), also when the set is read from disk: it is kept with the set, since finding it again would
    rebuild the generator's roadmap (minutes on a large world)."""
    cfg = scenario_config(cfg)
    if not cfg.world and (cfg.source != "named" or not cfg.episodes):
        raise ValueError("scenario.world: no world given; name one in worlds/ or a world file's path "
                         "(scenario.world=path/to/world.yaml)")
    if cfg.source in ("generator", "crowd") and cfg.num_scenarios < 0:
        raise ValueError(f"scenario.num_scenarios: must be >= 0, got {cfg.num_scenarios}")
    if cfg.source == "generator":
        world = _load(cfg.world, robot_radius)
        made: list[ScenarioGenerator] = []

        def generate() -> list[Scenario]:
            made.append(ScenarioGenerator(world, cfg.generator, robot_radius))
            return made[0].sample(cfg.num_scenarios, cfg.seed, processes)

        found: list[str] = []  # kept with the set as they are; named after the world file it is loaded from now
        scenarios = cached_scenarios(  # generated once, then read from disk (sfw_rl/worlds/scenario_cache.py)
            world, cfg.generator, robot_radius, cfg.num_scenarios, cfg.seed, generate, found,
            lambda: split_roadmap_problems(made[0]))
        if notes is not None:
            notes += [f"{world.path or world.name}: {line}" for line in found]
        if cfg.include_world_scenarios:
            scenarios += [s for name, s in world.scenarios.items() if name not in cfg.generator.holdout]
        if not scenarios:
            raise ValueError(f"scenario.num_scenarios: 0 generated and no scenario of {world.name} included "
                             "(scenario.include_world_scenarios=false, or all held out): an empty set")
        return [(world, scenarios)]
    if cfg.source == "crowd":
        if cfg.num_scenarios < 1:
            raise ValueError(f"scenario.num_scenarios: a crowd set needs >= 1 scenario, got {cfg.num_scenarios}")
        world = _load(cfg.world, robot_radius)
        return [(world, CrowdGenerator(world, cfg.crowd, robot_radius).sample(cfg.num_scenarios, cfg.seed))]
    if cfg.source != "named":
        raise ValueError(f"scenario.source: expected 'generator', 'named' or 'crowd', got {cfg.source!r}")
    if not cfg.episodes:
        world = _load(cfg.world, robot_radius)
        return [(world, list(world.scenarios.values()))]
    groups: dict[str, tuple[World, list[Scenario]]] = {}
    for ref in cfg.episodes:
        if ref.world not in groups:
            groups[ref.world] = (_load(ref.world, robot_radius), [])
        world, chosen = groups[ref.world]
        chosen.append(world.scenario(ref.scenario))
    return list(groups.values())
