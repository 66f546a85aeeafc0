"""World files: load, validate and describe the static map and its scenarios.

A world is a YAML file in ``worlds/`` (see ``docs/world-format.md``). Loading validates every field and
fails with one line that names the file and the field (``WorldError``), because a typo in a world file
should never surface as a shape error deep inside the simulator.

The loaded :class:`World` is plain numpy/Python; :meth:`World.tensors` turns the static geometry into
torch tensors on a device, once, for the simulator and the planner to share.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

BEHAVIOURS = ("walking", "static")
DEFAULT_ROBOT_RADIUS = 0.4


class WorldError(ValueError):
    """A world file is malformed; the message is one line naming file and field."""


@dataclass(frozen=True)
class PedestrianSpec:
    start: tuple[float, float]
    waypoints: tuple[tuple[float, float], ...]
    cyclic: bool = True
    speed: float = 0.6
    radius: float = 0.35
    behaviour: str = "walking"
    delay: float = 0.0
    group: int | None = None


@dataclass(frozen=True)
class Randomisation:
    """Per-scenario ranges resampled at every reset (uniform)."""

    start_jitter: float = 0.0  # robot start position, metres (each axis)
    start_yaw_jitter: float = 0.0  # robot start yaw, radians
    goal_jitter: float = 0.0  # robot goal position, metres (each axis)
    ped_jitter: float = 0.0  # pedestrian start and waypoints, metres (each axis)
    speed_scale: tuple[float, float] = (1.0, 1.0)  # multiplies each pedestrian's desired speed
    delay_jitter: float = 0.0  # added to each pedestrian's start delay, seconds in [0, x]


@dataclass(frozen=True)
class Scenario:
    name: str
    description: str
    start: tuple[float, float, float]
    goal: tuple[float, float]
    pedestrians: tuple[PedestrianSpec, ...]
    randomisation: Randomisation
    time_limit: float = 60.0


@dataclass
class World:
    """A validated world: bounds, wall segments, circular obstacles and named scenarios."""

    name: str
    path: Path | None
    bounds: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax
    segments: np.ndarray  # [S, 4] x0, y0, x1, y1 (walls and box edges)
    circles: np.ndarray  # [K, 3] cx, cy, r
    scenarios: dict[str, Scenario]
    boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4, 2)))  # [NB, 4, 2] solid box corners
    # [S] which wall polyline (or box) each segment belongs to: pedestrians feel each wall once, at its
    # nearest point, so a vertex shared by two segments does not push twice
    segment_group: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    description: str = ""
    _cache: dict[Any, Any] = field(default_factory=dict, repr=False)

    def scenario(self, name: str) -> Scenario:
        if name not in self.scenarios:
            known = ", ".join(self.scenarios)
            raise KeyError(f"{self.path or self.name}: no scenario {name!r} (known: {known})")
        return self.scenarios[name]

    def clearance(self, xy: np.ndarray) -> np.ndarray:
        """Distance from points [..., 2] to the nearest wall segment or obstacle circle."""
        return _by_chunks(xy, len(self.segments) + len(self.circles),
                          lambda part: clearance(part, self.segments, self.circles))

    def inside_solid(self, xy: np.ndarray) -> np.ndarray:
        """Whether points lie inside a circular or box obstacle (walls themselves have no inside)."""
        return _by_chunks(xy, len(self.circles) + 4 * len(self.boxes),
                          lambda part: inside_circles(part, self.circles) | inside_boxes(part, self.boxes))

    def inside_bounds(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        x0, y0, x1, y1 = self.bounds
        xy = np.asarray(xy, dtype=np.float64)
        return (
            (xy[..., 0] >= x0 + margin)
            & (xy[..., 0] <= x1 - margin)
            & (xy[..., 1] >= y0 + margin)
            & (xy[..., 1] <= y1 - margin)
        )


_POINT_PAIRS = 2_000_000  # point x obstacle pairs a geometry query holds at once (~16 MB a temporary)


def _by_chunks(xy: np.ndarray, obstacles: int, query: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """``query`` over points [..., 2] a chunk at a time, so that its [points, obstacles] temporaries stay
    bounded: the generator's edge samples over an imported map's ~800 segments took ~4 GB in one piece.
    Every point's answer is computed alone, so the chunks change no value."""
    xy = np.asarray(xy, dtype=np.float64)
    flat = xy.reshape(-1, 2)
    step = max(1, _POINT_PAIRS // max(1, obstacles))
    if len(flat) <= step:
        return query(xy)
    return np.concatenate([query(flat[i:i + step]) for i in range(0, len(flat), step)]).reshape(xy.shape[:-1])


def clearance(xy: np.ndarray, segments: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """Euclidean distance from points [..., 2] to the closest segment or circle boundary (numpy)."""
    xy = np.asarray(xy, dtype=np.float64)
    best = np.full(xy.shape[:-1], np.inf)
    if len(segments):
        a, b = segments[:, :2], segments[:, 2:]
        ab = b - a
        ap = xy[..., None, :] - a
        denom = np.maximum((ab * ab).sum(-1), 1e-12)
        t = np.clip((ap * ab).sum(-1) / denom, 0.0, 1.0)
        d = np.linalg.norm(ap - t[..., None] * ab, axis=-1)
        best = np.minimum(best, d.min(-1))
    if len(circles):
        d = np.abs(np.linalg.norm(xy[..., None, :] - circles[:, :2], axis=-1) - circles[:, 2])
        best = np.minimum(best, d.min(-1))
    return best


def inside_boxes(xy: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Whether points [..., 2] lie inside any solid box (convex, counter-clockwise corners [NB,4,2])."""
    xy = np.asarray(xy, dtype=np.float64)
    if not len(boxes):
        return np.zeros(xy.shape[:-1], dtype=bool)
    a = boxes
    b = np.roll(boxes, -1, axis=1)
    rel = xy[..., None, None, :] - a  # [..., NB, 4, 2]
    edge = b - a
    cross = edge[..., 0] * rel[..., 1] - edge[..., 1] * rel[..., 0]
    return (cross > 0).all(-1).any(-1)


def inside_circles(xy: np.ndarray, circles: np.ndarray) -> np.ndarray:
    if not len(circles):
        return np.zeros(np.asarray(xy).shape[:-1], dtype=bool)
    d = np.linalg.norm(np.asarray(xy)[..., None, :] - circles[:, :2], axis=-1)
    return (d < circles[:, 2]).any(-1)


# --------------------------------------------------------------------------------------------------
# parsing helpers: each raises WorldError naming file and field


def _kind(v: Any) -> str:
    """What a YAML value is, in a user's words (an empty entry is ``null``)."""
    return "nothing (null)" if v is None else f"{type(v).__name__} {v!r}"[:80]


class _Ctx:
    def __init__(self, source: str):
        self.source = source

    def fail(self, where: str, msg: str) -> WorldError:
        return WorldError(f"{self.source}: {where}: {msg}")

    def require(self, d: dict, key: str, where: str) -> Any:
        if not isinstance(d, dict):
            raise self.fail(where, f"expected a mapping, got {_kind(d)}")
        if key not in d:
            raise self.fail(f"{where}.{key}" if where else key, "missing required field")
        return d[key]

    def number(self, v: Any, where: str, *, positive: bool = False, nonneg: bool = False) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(where, f"expected a finite number, got {v!r}")
        if positive and v <= 0:
            raise self.fail(where, f"must be > 0, got {v!r}")
        if nonneg and v < 0:
            raise self.fail(where, f"must be >= 0, got {v!r}")
        return float(v)

    def vec(self, v: Any, n: int, where: str) -> tuple[float, ...]:
        if not isinstance(v, (list, tuple)) or len(v) != n:
            raise self.fail(where, f"expected a list of {n} numbers, got {v!r}")
        return tuple(self.number(x, f"{where}[{i}]") for i, x in enumerate(v))

    def check_keys(self, d: dict, allowed: set[str], where: str) -> None:
        if not isinstance(d, dict):  # a null, a number or a list where a mapping belongs
            raise self.fail(where, f"expected a mapping, got {_kind(d)}")
        unknown = set(d) - allowed
        if unknown:
            raise self.fail(
                f"{where}.{sorted(unknown)[0]}" if where else sorted(unknown)[0],
                f"unknown field (allowed: {', '.join(sorted(allowed))})",
            )


def _segments_intersect(p1, p2, q1, q2) -> bool:
    """Proper or touching intersection of two closed segments (2D)."""

    def orient(a, b, c):
        v = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return 0 if abs(v) < 1e-12 else (1 if v > 0 else -1)

    def on_seg(a, b, c):
        return min(a[0], b[0]) - 1e-12 <= c[0] <= max(a[0], b[0]) + 1e-12 and min(a[1], b[1]) - 1e-12 <= c[
            1
        ] <= max(a[1], b[1]) + 1e-12

    o1, o2, o3, o4 = orient(p1, p2, q1), orient(p1, p2, q2), orient(q1, q2, p1), orient(q1, q2, p2)
    if o1 != o2 and o3 != o4:
        return True
    return (
        (o1 == 0 and on_seg(p1, p2, q1))
        or (o2 == 0 and on_seg(p1, p2, q2))
        or (o3 == 0 and on_seg(q1, q2, p1))
        or (o4 == 0 and on_seg(q1, q2, p2))
    )


def _parse_walls(ctx: _Ctx, walls: Any) -> tuple[list[tuple[float, float, float, float]], list[int]]:
    """Segments of all walls and, for each, the index of the wall (polyline) it belongs to."""
    if not isinstance(walls, list):
        raise ctx.fail("walls", "expected a list of polylines")
    segs: list[tuple[float, float, float, float]] = []
    groups: list[int] = []
    for wi, wall in enumerate(walls):
        where = f"walls[{wi}]"
        if isinstance(wall, list):
            wall = {"points": wall}
        ctx.check_keys(wall, {"points", "closed"}, where)
        pts_raw = ctx.require(wall, "points", where)
        closed = wall.get("closed", False)
        if not isinstance(closed, bool):
            raise ctx.fail(f"{where}.closed", f"expected true or false, got {closed!r}")
        if not isinstance(pts_raw, list) or len(pts_raw) < 2:
            raise ctx.fail(f"{where}.points", "expected a list of at least 2 [x, y] points")
        pts = [ctx.vec(p, 2, f"{where}.points[{i}]") for i, p in enumerate(pts_raw)]
        if closed:
            if len(pts) < 3:
                raise ctx.fail(f"{where}.points", "a closed wall needs at least 3 points")
            pts = pts + [pts[0]]
        wall_segs = []
        for i in range(len(pts) - 1):
            a, b = pts[i], pts[i + 1]
            if math.hypot(b[0] - a[0], b[1] - a[1]) < 1e-6:
                raise ctx.fail(f"{where}.points[{i + 1}]", "degenerate wall: zero-length segment")
            wall_segs.append((a, b))
        n = len(wall_segs)
        for i in range(n):
            for j in range(i + 2, n):
                if closed and i == 0 and j == n - 1:
                    continue  # first and last segments of a closed polygon share a vertex
                if _segments_intersect(*wall_segs[i], *wall_segs[j]):
                    raise ctx.fail(f"{where}.points", f"self-intersecting wall (segments {i} and {j} cross)")
        segs.extend((a[0], a[1], b[0], b[1]) for a, b in wall_segs)
        groups.extend([wi] * len(wall_segs))
    return segs, groups


def _parse_obstacles(ctx: _Ctx, obstacles: Any) -> tuple[list, list, list]:
    if obstacles is None:
        return [], [], []
    if not isinstance(obstacles, list):
        raise ctx.fail("obstacles", "expected a list")
    segs, circles, boxes = [], [], []
    for oi, ob in enumerate(obstacles):
        where = f"obstacles[{oi}]"
        if not isinstance(ob, dict) or len(ob) != 1 or next(iter(ob)) not in ("box", "circle"):
            raise ctx.fail(where, "expected {box: {...}} or {circle: {...}}")
        kind, spec = next(iter(ob.items()))
        where = f"{where}.{kind}"
        if kind == "box":
            ctx.check_keys(spec, {"center", "size", "yaw"}, where)
            cx, cy = ctx.vec(ctx.require(spec, "center", where), 2, f"{where}.center")
            w, h = ctx.vec(ctx.require(spec, "size", where), 2, f"{where}.size")
            if w <= 0 or h <= 0:
                raise ctx.fail(f"{where}.size", "box sides must be > 0")
            yaw = ctx.number(spec.get("yaw", 0.0), f"{where}.yaw")
            c, s = math.cos(yaw), math.sin(yaw)
            corners = [(dx * w / 2, dy * h / 2) for dx, dy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            pts = [(cx + c * x - s * y, cy + s * x + c * y) for x, y in corners]
            boxes.append(pts)
            for i in range(4):
                a, b = pts[i], pts[(i + 1) % 4]
                segs.append((a[0], a[1], b[0], b[1]))
        else:
            ctx.check_keys(spec, {"center", "radius"}, where)
            cx, cy = ctx.vec(ctx.require(spec, "center", where), 2, f"{where}.center")
            r = ctx.number(ctx.require(spec, "radius", where), f"{where}.radius", positive=True)
            circles.append((cx, cy, r))
    return segs, circles, boxes


def _parse_randomisation(ctx: _Ctx, spec: Any, where: str) -> Randomisation:
    if spec is None:
        return Randomisation()
    allowed = set(Randomisation.__dataclass_fields__)
    ctx.check_keys(spec, allowed, where)
    kw: dict[str, Any] = {}
    for k in allowed - {"speed_scale"}:
        if k in spec:
            kw[k] = ctx.number(spec[k], f"{where}.{k}", nonneg=True)
    if "speed_scale" in spec:
        lo, hi = ctx.vec(spec["speed_scale"], 2, f"{where}.speed_scale")
        if not 0 < lo <= hi:
            raise ctx.fail(f"{where}.speed_scale", f"expected 0 < low <= high, got {[lo, hi]}")
        kw["speed_scale"] = (lo, hi)
    return Randomisation(**kw)


def _parse_pedestrian(ctx: _Ctx, spec: Any, where: str) -> PedestrianSpec:
    allowed = {"start", "waypoints", "cyclic", "speed", "radius", "behaviour", "behavior", "delay", "group"}
    ctx.check_keys(spec, allowed, where)
    start = ctx.vec(ctx.require(spec, "start", where), 2, f"{where}.start")
    behaviour = spec.get("behaviour", spec.get("behavior", "walking"))
    if behaviour not in BEHAVIOURS:
        raise ctx.fail(f"{where}.behaviour", f"expected one of {BEHAVIOURS}, got {behaviour!r}")
    wps_raw = spec.get("waypoints", [])
    if not isinstance(wps_raw, list):
        raise ctx.fail(f"{where}.waypoints", "expected a list of [x, y] points")
    wps = tuple(ctx.vec(p, 2, f"{where}.waypoints[{i}]") for i, p in enumerate(wps_raw))
    if behaviour == "walking" and not wps:
        raise ctx.fail(f"{where}.waypoints", "a walking pedestrian needs at least one waypoint")
    cyclic = spec.get("cyclic", True)
    if not isinstance(cyclic, bool):
        raise ctx.fail(f"{where}.cyclic", f"expected true or false, got {cyclic!r}")
    group = spec.get("group")
    if group is not None and (isinstance(group, bool) or not isinstance(group, int)):
        raise ctx.fail(f"{where}.group", f"expected an integer id, got {group!r}")
    return PedestrianSpec(
        start=start,  # type: ignore[arg-type]
        waypoints=wps,  # type: ignore[arg-type]
        cyclic=cyclic,
        speed=ctx.number(spec.get("speed", 0.6), f"{where}.speed", positive=True),
        radius=ctx.number(spec.get("radius", 0.35), f"{where}.radius", positive=True),
        behaviour=behaviour,
        delay=ctx.number(spec.get("delay", 0.0), f"{where}.delay", nonneg=True),
        group=group,
    )


def plain_point(xy: Any, digits: int = 3) -> tuple[float, ...]:
    """A point for a message: plain rounded floats (numpy's scalars print as ``np.float64(...)``)."""
    return tuple(round(float(v), digits) for v in np.asarray(xy).ravel())


def _check_free(ctx: _Ctx, world: World, xy, radius: float, where: str) -> None:
    xy = np.asarray(xy, dtype=np.float64)
    if not world.inside_bounds(xy):
        raise ctx.fail(where, f"{plain_point(xy)} lies outside the map bounds {world.bounds}")
    if world.inside_solid(xy) or world.clearance(xy) < radius:
        raise ctx.fail(where, f"{plain_point(xy)} lies inside a wall or obstacle (clearance < {radius} m)")


def parse_world(data: Any, source: str = "<world>", robot_radius: float = DEFAULT_ROBOT_RADIUS) -> World:
    """Validate a world mapping (from YAML) and build a :class:`World`."""
    ctx = _Ctx(source)
    if not isinstance(data, dict):
        raise ctx.fail("<top>", "expected a mapping at the top level")
    if "image" in data and "resolution" in data and "walls" not in data:
        raise ctx.fail("image", "this is a ROS map_server map, not a world file: make a world of it with "
                                f"`python -m sfw_rl.worlds import-map {source} --out <world.yaml>`")
    ctx.check_keys(data, {"name", "description", "bounds", "walls", "obstacles", "scenarios"}, "")
    name = ctx.require(data, "name", "")
    if not isinstance(name, str) or not name:
        raise ctx.fail("name", f"expected a non-empty string, got {name!r}")
    x0, y0, x1, y1 = ctx.vec(ctx.require(data, "bounds", ""), 4, "bounds")
    if not (x1 > x0 and y1 > y0):
        raise ctx.fail("bounds", "expected [xmin, ymin, xmax, ymax] with xmax > xmin and ymax > ymin")
    segs, groups = _parse_walls(ctx, ctx.require(data, "walls", ""))
    box_segs, circles, boxes = _parse_obstacles(ctx, data.get("obstacles"))
    first_box = max(groups, default=-1) + 1
    groups += [first_box + i // 4 for i in range(len(box_segs))]  # a box's 4 edges form one obstacle
    segs += box_segs
    world = World(
        name=name,
        path=None,
        bounds=(x0, y0, x1, y1),
        segments=np.asarray(segs, dtype=np.float64).reshape(-1, 4),
        circles=np.asarray(circles, dtype=np.float64).reshape(-1, 3),
        scenarios={},
        boxes=np.asarray(boxes, dtype=np.float64).reshape(-1, 4, 2),
        segment_group=np.asarray(groups, dtype=np.int64),
        description=str(data.get("description", "")),
    )
    scen_raw = ctx.require(data, "scenarios", "")
    if not isinstance(scen_raw, dict) or not scen_raw:
        raise ctx.fail("scenarios", "expected a non-empty mapping of scenario name to scenario")
    for sname, spec in scen_raw.items():
        where = f"scenarios.{sname}"
        ctx.check_keys(spec, {"description", "robot", "pedestrians", "randomisation", "randomization",
                              "time_limit"}, where)
        robot = ctx.require(spec, "robot", where)
        ctx.check_keys(robot, {"start", "goal"}, f"{where}.robot")
        start = ctx.vec(ctx.require(robot, "start", f"{where}.robot"), 3, f"{where}.robot.start")
        goal = ctx.vec(ctx.require(robot, "goal", f"{where}.robot"), 2, f"{where}.robot.goal")
        _check_free(ctx, world, start[:2], robot_radius, f"{where}.robot.start")
        _check_free(ctx, world, goal, robot_radius, f"{where}.robot.goal")
        peds_raw = spec.get("pedestrians", []) or []
        if not isinstance(peds_raw, list):
            raise ctx.fail(f"{where}.pedestrians", "expected a list")
        peds = []
        for pi, p in enumerate(peds_raw):
            pw = f"{where}.pedestrians[{pi}]"
            ped = _parse_pedestrian(ctx, p, pw)
            _check_free(ctx, world, ped.start, ped.radius * 0.5, f"{pw}.start")
            for wi, wp in enumerate(ped.waypoints):
                _check_free(ctx, world, wp, ped.radius * 0.5, f"{pw}.waypoints[{wi}]")
            peds.append(ped)
        rand = _parse_randomisation(ctx, spec.get("randomisation", spec.get("randomization")),
                                    f"{where}.randomisation")
        world.scenarios[str(sname)] = Scenario(
            name=str(sname),
            description=str(spec.get("description", "")),
            start=start,  # type: ignore[arg-type]
            goal=goal,  # type: ignore[arg-type]
            pedestrians=tuple(peds),
            randomisation=rand,
            time_limit=ctx.number(spec.get("time_limit", 60.0), f"{where}.time_limit", positive=True),
        )
    return world


WORLDS_DIR = Path(__file__).resolve().parents[2] / "worlds"


def resolve_world_path(name_or_path: str | Path) -> Path:
    """A world by file path or by name (``worlds/<name>.yaml``)."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") and p.exists():
        return p
    cand = WORLDS_DIR / f"{name_or_path}.yaml"
    if cand.exists():
        return cand
    known = ", ".join(sorted(q.stem for q in WORLDS_DIR.glob("*.yaml")))
    raise WorldError(f"{name_or_path}: no such world file (worlds/ has: {known})")


def world_file_key(name_or_path: str | Path) -> str:
    """One key per world file, whether it is named (``paper_train``) or given by a path: its resolved path, or
    the text as given when no file matches (the run that loads it says so)."""
    try:
        return str(resolve_world_path(name_or_path).resolve())
    except WorldError:
        return str(name_or_path)


def yaml_failure(path: Path, e: Exception) -> str:
    """One line for a YAML file that did not parse: the file, the line where the parser stopped (when it
    says), and why; a file that is not text says so."""
    if isinstance(e, UnicodeDecodeError):
        return f"{path}: <yaml>: not a text file (not UTF-8)"
    mark = getattr(e, "problem_mark", None)
    where = f"line {mark.line + 1}" if mark is not None else "<yaml>"
    return f"{path}: {where}: not valid YAML ({getattr(e, 'problem', None) or str(e).splitlines()[0]})"


def load_world(name_or_path: str | Path, robot_radius: float = DEFAULT_ROBOT_RADIUS) -> World:
    """Load and validate a world by name or path; raises :class:`WorldError` with one clear line."""
    path = resolve_world_path(name_or_path)
    try:
        data = yaml.safe_load(path.read_text())
    except (UnicodeDecodeError, yaml.YAMLError) as e:
        raise WorldError(yaml_failure(path, e)) from None
    world = parse_world(data, source=str(path), robot_radius=robot_radius)
    world.path = path
    return world
