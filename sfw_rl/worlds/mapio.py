"""ROS ``map_server`` occupancy grids in and out: ``import-map`` and ``export-map``.

A map_server map is a YAML file (``image``, ``resolution``, ``origin: [x, y, yaw]``, ``negate``,
``occupied_thresh``, ``free_thresh``, all required as nav2's map_server requires them, and ``mode``,
trinary by default) beside a greyscale PGM/PNG image. Reading follows
map_server's trinary rule: a pixel's occupancy is ``p = (255 - v) / 255`` (``v / 255`` when ``negate``),
occupied above ``occupied_thresh``, free below ``free_thresh``, unknown in between, and unknown counts as
occupied here.

**Import** traces the boundary of the free space (marching squares, ``contourpy``, on the grid split into
2 x 2 sub-cells, its vertices then snapped to cell corners: the exact pixel boundary, vectorised),
simplifies each loop (Douglas-Peucker within one cell, so a pixel staircase becomes one straight wall)
and writes it as wall polylines in map coordinates, so every wall lies within one cell of the map's
free/occupied boundary. Free pockets smaller than ``min_free_area`` are dropped; occupied islands of
any size inside free space are kept. Long loops are cut into polylines of at most ``max_segments``
segments: pedestrians feel each polyline once, at its nearest point, so both sides of a corridor still
push. The world's bounds are the free space's extent plus a cell. One placeholder scenario is written
(the longest route of the generator's roadmap, no people) unless scenarios come from a file
(``--scenarios``).

**Export** rasterises any world at ``resolution``: a cell is occupied when a wall passes through it (a
4-connected supercover line, so free space never leaks through a diagonal wall) or it lies in a solid
obstacle; free cells that no scenario's robot can reach are written as
unknown. Values are map_saver's (free 254, occupied 0, unknown 205) in a binary PGM, with the YAML beside
(``free_thresh: 0.196``, as in nav2's example maps, so that 205 reads back as unknown).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from sfw_rl.sim.world import DEFAULT_ROBOT_RADIUS, World, WorldError, load_world, parse_world, yaml_failure

MAP_FIELDS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
FREE, OCCUPIED, UNKNOWN = 254, 0, 205  # map_saver's trinary pixel values


class MapError(WorldError):
    """A map file is malformed; the message is one line naming the file and the field."""


@dataclass
class OccupancyMap:
    """A parsed map: ``free[H, W]`` (row 0 = the image's top row, i.e. the largest y) and its placement."""

    free: np.ndarray  # bool [H, W]
    occupied: np.ndarray  # bool [H, W]; neither free nor occupied = unknown
    resolution: float
    origin: tuple[float, float, float]  # x, y of the lower-left pixel's lower-left corner, and yaw
    source: Path

    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape  # type: ignore[return-value]


# ------------------------------------------------------------------------------------------ reading


def _fail(path: Path, field: str, msg: str) -> MapError:
    return MapError(f"{path}: {field}: {msg}")


def _number(path: Path, meta: dict, key: str) -> float:
    if key not in meta:
        raise _fail(path, key, "missing required field")
    v = meta[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise _fail(path, key, f"expected a finite number, got {v!r}")
    return float(v)


def _read_yaml(path: Path, error: type[Exception], what: str):
    """The parsed YAML of ``path``, or ``error`` with one line naming the file."""
    if not path.is_file():
        raise error(f"{path}: no such {what}")
    try:
        return yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as e:
        raise error(yaml_failure(path, e)) from None


def read_map(path: str | Path) -> OccupancyMap:
    """Parse a map_server YAML and its image; raises :class:`MapError` with one line naming file and field."""
    path = Path(path)
    meta = _read_yaml(path, MapError, "map file")
    if not isinstance(meta, dict):
        raise _fail(path, "<top>", "expected a mapping of map_server fields (image, resolution, origin, ...)")
    if "image" not in meta:
        raise _fail(path, "image", "missing required field")
    if not isinstance(meta["image"], str) or not meta["image"]:
        raise _fail(path, "image", f"expected a file name, got {meta['image']!r}")
    resolution = _number(path, meta, "resolution")
    if resolution <= 0:
        raise _fail(path, "resolution", f"must be > 0 (metres per pixel), got {resolution:g}")
    if "origin" not in meta:
        raise _fail(path, "origin", "missing required field")
    origin = meta["origin"]
    if (not isinstance(origin, list) or len(origin) not in (2, 3)
            or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) for v in origin)):
        raise _fail(path, "origin", f"expected [x, y, yaw] (metres, radians), got {origin!r}")
    ox, oy, yaw = (float(v) for v in (list(origin) + [0.0])[:3])
    if "negate" not in meta:
        raise _fail(path, "negate", "missing required field")
    negate = meta["negate"]
    if negate not in (0, 1) or (not isinstance(negate, (bool, int))):
        raise _fail(path, "negate", f"expected 0 or 1, got {negate!r}")
    occ_t = _number(path, meta, "occupied_thresh")
    free_t = _number(path, meta, "free_thresh")
    for key, v in (("occupied_thresh", occ_t), ("free_thresh", free_t)):
        if not 0.0 <= v <= 1.0:
            raise _fail(path, key, f"must lie in [0, 1], got {v:g}")
    if free_t >= occ_t:
        raise _fail(path, "free_thresh", f"must be below occupied_thresh ({occ_t:g}), got {free_t:g}")
    mode = meta.get("mode", "trinary")
    if mode not in ("trinary", "scale"):
        raise _fail(path, "mode", f"expected trinary or scale (raw is not supported), got {mode!r}")
    unknown = sorted(set(meta) - set(MAP_FIELDS))
    if unknown:
        raise _fail(path, unknown[0], f"unknown field (map_server fields: {', '.join(MAP_FIELDS)})")

    image = (path.parent / meta["image"]).resolve() if not Path(meta["image"]).is_absolute() else Path(meta["image"])
    if not image.is_file():
        raise _fail(path, "image", f"no such file {image}")
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(image) as im:
            im.load()
            mode_ = im.mode
            if mode_ == "1":
                im = im.convert("L")
            elif mode_ != "L":
                raise _fail(path, "image", f"{image.name} is a {mode_} image; expected a greyscale 8-bit PGM/PNG")
            pixels = np.asarray(im, dtype=np.float64)
    except (UnidentifiedImageError, OSError) as e:
        raise _fail(path, "image", f"{image.name} is not a readable image ({str(e).splitlines()[0][:80]})") from None
    if pixels.ndim != 2 or min(pixels.shape) < 2:
        raise _fail(path, "image", f"{image.name}: expected a 2-D image of at least 2 x 2 pixels")
    p = pixels / 255.0 if negate else (255.0 - pixels) / 255.0
    occupied = p > occ_t
    free = p < free_t
    if not free.any():
        raise _fail(path, "image", f"{image.name} has no free cells (check negate and free_thresh)")
    return OccupancyMap(free=free, occupied=occupied, resolution=resolution, origin=(ox, oy, yaw), source=path)


# ------------------------------------------------------------------------------------------ vectorising


def _rdp_closed(loop: np.ndarray, tol: float) -> np.ndarray:
    """Douglas-Peucker of a closed loop [N,2] (first point not repeated): the kept vertices, in order."""
    n = len(loop)
    if n <= 4:
        return loop
    far = int(np.argmax(np.linalg.norm(loop - loop[0], axis=1)))
    keep = np.zeros(n + 1, dtype=bool)
    pts = np.concatenate((loop, loop[:1]))
    keep[[0, far, n]] = True
    stack = [(0, far), (far, n)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        a, b = pts[i], pts[j]
        ab = b - a
        seg = pts[i + 1 : j] - a
        length = float(np.hypot(*ab))
        if length < 1e-12:
            d = np.linalg.norm(seg, axis=1)
        else:
            d = np.abs(ab[0] * seg[:, 1] - ab[1] * seg[:, 0]) / length
        k = int(np.argmax(d))
        if d[k] > tol:
            m = i + 1 + k
            keep[m] = True
            stack += [(i, m), (m, j)]
    return pts[:n][keep[:n]]


def _self_intersects(loop: np.ndarray) -> bool:
    """Whether a closed polygon [N,2] touches or crosses itself (all segment pairs at once)."""
    a = loop
    b = np.roll(loop, -1, axis=0)
    n = len(loop)
    i, j = np.triu_indices(n, 2)
    keep = ~((i == 0) & (j == n - 1))  # first and last segments share a vertex
    i, j = i[keep], j[keep]

    def orient(p, q, r):
        v = (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])
        return np.sign(np.where(np.abs(v) < 1e-12, 0.0, v))

    def on_seg(p, q, r):
        lo, hi = np.minimum(p, q) - 1e-12, np.maximum(p, q) + 1e-12
        return ((r >= lo) & (r <= hi)).all(-1)

    p1, p2, q1, q2 = a[i], b[i], a[j], b[j]
    o1, o2, o3, o4 = orient(p1, p2, q1), orient(p1, p2, q2), orient(q1, q2, p1), orient(q1, q2, p2)
    hit = (o1 != o2) & (o3 != o4)
    hit |= (o1 == 0) & on_seg(p1, p2, q1)
    hit |= (o2 == 0) & on_seg(p1, p2, q2)
    hit |= (o3 == 0) & on_seg(q1, q2, p1)
    hit |= (o4 == 0) & on_seg(q1, q2, p2)
    return bool(hit.any())


def _exact_boundary(loop: np.ndarray, resolution: float, tolerance: float, up: int) -> np.ndarray:
    """Simplified boundary polygon of a marching-squares loop on the sub-cell grid.

    Every vertex lies on a cell edge, a quarter cell from a cell corner; snapped to the nearest corner, the
    loop becomes the exact pixel boundary (square corners, no cut-off), which Douglas-Peucker then
    simplifies within ``tolerance`` cells. Where snapping makes the loop touch itself (pixels meeting
    diagonally), the unsnapped loop is simplified instead; where even that self-intersects, it is kept
    as traced.
    """
    tol = tolerance * resolution
    candidates = []
    if up == 2:
        snapped = np.round(loop / resolution) * resolution
        keep = np.any(np.abs(snapped - np.roll(snapped, 1, axis=0)) > 1e-9, axis=1)
        snapped = snapped[keep]
        if len(snapped) >= 3:
            candidates.append(_rdp_closed(snapped, tol))
    candidates.append(_rdp_closed(loop, tol))
    for cand in candidates:
        if len(cand) >= 3 and not _self_intersects(cand):
            return cand
    return loop


def _signed_area(loop: np.ndarray) -> float:
    x, y = loop[:, 0], loop[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def free_space_loops(free: np.ndarray, resolution: float, origin: tuple[float, float, float],
                     tolerance: float = 1.0, min_free_area: float = 1.0) -> list[np.ndarray]:
    """Closed boundary loops [N,2] (map coordinates, first point not repeated) of the free space.

    ``tolerance`` is the simplification error in cells; free regions (counter-clockwise loops) under
    ``min_free_area`` square metres are dropped, holes (occupied islands, clockwise) are all kept.
    """
    import contourpy

    # each cell as 2 x 2 sub-cells: marching squares then cuts corners by a quarter cell instead of half
    up = 2 if free.size <= 4_000_000 else 1
    fine = np.repeat(np.repeat(free[::-1], up, 0), up, 1)  # row 0 = lowest y
    h, w = fine.shape
    z = np.zeros((h + 2, w + 2))
    z[1:-1, 1:-1] = fine
    sub = resolution / up
    xs = (np.arange(w + 2) - 0.5) * sub  # sub-cell centres (the pad's first one half a sub-cell outside)
    ys = (np.arange(h + 2) - 0.5) * sub
    lines = contourpy.contour_generator(xs, ys, z, line_type="Separate").lines(0.5)
    ox, oy, yaw = origin
    c, s = math.cos(yaw), math.sin(yaw)
    loops = []
    for line in lines:
        loop = np.asarray(line, dtype=np.float64)
        if len(loop) > 1 and np.allclose(loop[0], loop[-1]):
            loop = loop[:-1]
        if len(loop) < 3:
            continue
        area = _signed_area(loop)
        if area > 0 and area < min_free_area:
            continue
        loop = _exact_boundary(loop, resolution, tolerance, up)
        if len(loop) < 3:
            continue
        loops.append(np.stack((ox + c * loop[:, 0] - s * loop[:, 1], oy + s * loop[:, 0] + c * loop[:, 1]), -1))
    return loops


def loops_to_walls(loops: list[np.ndarray], max_segments: int = 24, digits: int = 3) -> list[dict]:
    """World-format walls from closed loops: a loop of up to ``max_segments`` segments stays one closed
    polyline; a longer one is cut into consecutive open polylines of about equal length."""
    walls = []
    for loop in loops:
        pts = np.round(loop, digits)
        keep = np.ones(len(pts), dtype=bool)
        keep[1:] = np.any(np.abs(np.diff(pts, axis=0)) > 0, axis=1)
        pts = pts[keep]
        if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
            pts = pts[:-1]
        if len(pts) < 3:
            continue
        n = len(pts)
        if n <= max_segments:
            walls.append({"points": pts.tolist(), "closed": True})
            continue
        ring = np.concatenate((pts, pts[:1]))
        parts = math.ceil(n / max_segments)
        cuts = np.linspace(0, n, parts + 1).round().astype(int)
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            walls.append({"points": ring[a : b + 1].tolist()})
    return walls


def _bounds(free: np.ndarray, resolution: float, origin: tuple[float, float, float]) -> list[float]:
    """Axis-aligned extent of the free cells plus one cell, in map coordinates."""
    rows, cols = np.nonzero(free[::-1])
    x = np.array([cols.min() - 1, cols.max() + 2]) * resolution
    y = np.array([rows.min() - 1, rows.max() + 2]) * resolution
    corners = np.array([[x[i], y[j]] for i in (0, 1) for j in (0, 1)])
    ox, oy, yaw = origin
    c, s = math.cos(yaw), math.sin(yaw)
    wx, wy = ox + c * corners[:, 0] - s * corners[:, 1], oy + s * corners[:, 0] + c * corners[:, 1]
    return [round(float(v), 3) for v in (wx.min(), wy.min(), wx.max(), wy.max())]


def free_cells(occ: OccupancyMap, regions: list[np.ndarray] | None = None) -> Callable[[np.ndarray], np.ndarray]:
    """Whether points [N,2] (map frame, metres) lie on free cells of ``occ`` (and, with ``regions``, inside
    one of these free-region loops: the traced ones, so specks of free cells under ``min_free_area`` out in
    unknown space do not count): the roadmap's marker of where an imported world is meant to be used (its
    walls trace the free cells, and the unknown or occupied cells outside or inside them are free space to
    the walls alone)."""
    from matplotlib.path import Path as Polygon

    ox, oy, yaw = occ.origin
    c, s = math.cos(yaw), math.sin(yaw)
    h, w = occ.shape
    polygons = None if regions is None else [Polygon(loop) for loop in regions]

    def mark(xy: np.ndarray) -> np.ndarray:
        dx, dy = xy[:, 0] - ox, xy[:, 1] - oy
        col = np.floor((c * dx + s * dy) / occ.resolution).astype(np.int64)
        row = h - 1 - np.floor((-s * dx + c * dy) / occ.resolution).astype(np.int64)  # row 0 = the top row
        inside = (row >= 0) & (row < h) & (col >= 0) & (col < w)
        out = np.zeros(len(xy), dtype=bool)
        out[inside] = occ.free[row[inside], col[inside]]
        if polygons is not None:
            in_region = np.zeros(len(xy), dtype=bool)
            for poly in polygons:
                in_region |= poly.contains_points(xy)
            out &= in_region
        return out

    return mark


def placeholder_scenario(world: World, robot_radius: float = DEFAULT_ROBOT_RADIUS,
                         anchored: Callable[[np.ndarray], np.ndarray] | None = None) -> dict:
    """A people-free scenario along the longest route of the world's roadmap (start and goal in the
    largest free region, 0.6 m from walls), so that an imported map loads and runs straight away.
    ``anchored``: where the world is meant to be used (:func:`free_cells` of the map it came from)."""
    from .generator import _build_roadmap, coarse_enough_spacing

    clearance = max(0.6, robot_radius + 0.2)
    try:  # a large map gets a coarser roadmap: it only has to find a long route, not cover every room
        rm = _build_roadmap(world, coarse_enough_spacing(world, clearance), clearance, anchored)
    except ValueError as e:
        raise WorldError(f"{e} (for the placeholder scenario: give your own with --scenarios)") from None
    if len(rm.nodes) < 2:
        raise WorldError(f"{world.name}: too little free space for a robot of radius {robot_radius} m")
    d = np.where(np.isfinite(rm.dist), rm.dist, -1.0)
    i, j = np.unravel_index(int(np.argmax(d)), d.shape)
    start, goal = rm.nodes[i], rm.nodes[j]
    step = rm.route(int(i), int(j))[1] - start
    yaw = math.atan2(step[1], step[0])
    length = float(rm.dist[i, j])
    part = ""
    if rm.cut_off:  # passages too narrow for the roadmap's clearance split the free space: say which part
        share = len(rm.nodes) / (len(rm.nodes) + rm.cut_off)
        part = (f" It covers the largest connected part of the free space, {100 * share:.0f}% of it: passages "
                f"narrower than about {2 * clearance:.1f} m part it from the rest.")
    return {
        "description": f"Placeholder: the longest roadmap route across the map ({length:.1f} m), no people.{part}",
        "robot": {"start": [round(float(start[0]), 3), round(float(start[1]), 3), round(yaw, 3)],
                  "goal": [round(float(goal[0]), 3), round(float(goal[1]), 3)]},
        "time_limit": float(min(180.0, round(20.0 + length / 0.25))),
        "pedestrians": [],
    }


def map_to_world(occ: OccupancyMap, name: str, tolerance: float = 1.0, min_free_area: float = 1.0,
                 max_segments: int = 24, scenarios: dict | None = None,
                 robot_radius: float = DEFAULT_ROBOT_RADIUS, source: str | None = None) -> dict:
    """A world mapping (as written to YAML) from an occupancy map; validated by the world parser."""
    loops = free_space_loops(occ.free, occ.resolution, occ.origin, tolerance, min_free_area)
    if not loops:
        raise MapError(f"{occ.source}: image: no free region of at least {min_free_area:g} m^2")
    walls = loops_to_walls(loops, max_segments)
    bounds = _bounds(occ.free, occ.resolution, occ.origin)
    if scenarios is None:
        bare = parse_world({"name": name, "bounds": bounds, "walls": walls,
                            "scenarios": {"_": {"robot": {"start": [bounds[0], bounds[1], 0.0],
                                                          "goal": [bounds[0], bounds[1]]}}}},
                           source=str(occ.source), robot_radius=0.0)
        regions = [loop for loop in loops if _signed_area(loop) > 0]  # free regions (holes run clockwise)
        scenarios = {"traverse": placeholder_scenario(bare, robot_radius, free_cells(occ, regions))}
    data = {
        "name": name,
        "description": f"Imported from {occ.source.name} ({occ.shape[1]} x {occ.shape[0]} cells of "
                       f"{occ.resolution:g} m); walls trace its free space.",
        "bounds": bounds,
        "walls": walls,
        "scenarios": scenarios,
    }
    parse_world(data, source=source or str(occ.source), robot_radius=robot_radius)
    return data


def dump_world(data: dict, header: str = "") -> str:
    """YAML text of a world mapping: one wall per line, scenarios in block style."""
    out = [f"# {line}" if line else "#" for line in header.splitlines()]
    out.append(f"name: {data['name']}")
    out.append(f"description: {yaml.safe_dump(data['description'], width=1 << 20).strip().removesuffix('...')}"
               .rstrip())
    out.append(f"bounds: [{', '.join(f'{v:g}' for v in data['bounds'])}]")
    out.append("walls:")
    for wall in data["walls"]:
        pts = ", ".join(f"[{x:g}, {y:g}]" for x, y in wall["points"])
        closed = ", closed: true" if wall.get("closed") else ""
        out.append(f"  - {{points: [{pts}]{closed}}}")
    for key in ("obstacles",):
        if data.get(key):
            out.append(yaml.safe_dump({key: data[key]}, sort_keys=False, default_flow_style=None).rstrip())
    out.append(yaml.safe_dump({"scenarios": data["scenarios"]}, sort_keys=False, default_flow_style=None,
                              width=110).rstrip())
    return "\n".join(out) + "\n"


def load_scenarios(path: str | Path) -> dict:
    """A mapping of scenario name to scenario (world-format fields), or a world file's ``scenarios``."""
    path = Path(path)
    data = _read_yaml(path, WorldError, "scenarios file")
    if isinstance(data, dict) and isinstance(data.get("scenarios"), dict):
        data = data["scenarios"]
    if not isinstance(data, dict) or not data:
        raise WorldError(f"{path}: scenarios: expected a non-empty mapping of scenario name to scenario")
    return data


def import_map(map_yaml: str | Path, out: str | Path, name: str | None = None, tolerance: float = 1.0,
               min_free_area: float = 1.0, max_segments: int = 24, scenarios: str | Path | None = None,
               robot_radius: float = DEFAULT_ROBOT_RADIUS) -> Path:
    """``import-map``: read a map_server map, write a world file to ``out``; returns the path."""
    occ = read_map(map_yaml)
    out = Path(out)
    name = name or out.stem
    scen = load_scenarios(scenarios) if scenarios is not None else None
    data = map_to_world(occ, name, tolerance, min_free_area, max_segments, scen, robot_radius,
                        source=str(scenarios) if scenarios is not None else None)
    cmd = f"python -m sfw_rl.worlds import-map {map_yaml} --out {out}"
    if scenarios is not None:
        cmd += f" --scenarios {scenarios}"
    header = (f"Generated by: {cmd}\n(walls from the map's free-space boundary, {tolerance:g}-cell "
              f"simplification; edit the map or the scenarios file, not this file)")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(dump_world(data, header))
    if scen is None:  # what was put in instead, so a placeholder on part of the map does not go unnoticed
        (name_, sc), = data["scenarios"].items()
        print(f"import-map: no --scenarios: one placeholder scenario {name_!r}: {sc['description']}", file=sys.stderr)
    else:  # loading checked the robots' starts and goals; the people's routes against the new walls are said here
        from .check import scenario_warnings

        world = load_world(out, robot_radius=robot_radius)
        for line in scenario_warnings(world, list(world.scenarios.values()), robot_radius):
            print(f"import-map: warning: {line} (`python -m sfw_rl.worlds check {out}` checks everything)",
                  file=sys.stderr)
    return out


# ------------------------------------------------------------------------------------------ writing


def rasterise(world: World, resolution: float = 0.05, unknown_unreachable: bool = True) -> np.ndarray:
    """The world as a map_saver image ``[H, W]`` uint8 (row 0 = top): free 254, occupied 0, unknown 205.

    The grid covers the world's bounds. Occupied: every cell a wall segment passes through (a supercover
    line, 4-connected, so free space never leaks through a diagonal wall), and every cell whose centre lies
    inside a solid obstacle or whose square a circle's boundary crosses. With ``unknown_unreachable``, free
    cells that no scenario's robot start connects to (4-way, through free cells) become unknown.
    """
    x0, y0, x1, y1 = world.bounds
    w = max(1, int(round((x1 - x0) / resolution)))
    h = max(1, int(round((y1 - y0) / resolution)))
    xs = x0 + (np.arange(w) + 0.5) * resolution
    ys = y0 + (np.arange(h) + 0.5) * resolution
    centres = np.stack(np.meshgrid(xs, ys), -1).reshape(-1, 2)  # row-major, row 0 = lowest y
    occupied = np.zeros(len(centres), dtype=bool)
    half = resolution / 2
    for seg in np.array_split(world.segments, max(1, len(world.segments) // 16)):
        if not len(seg):
            continue
        a, b = seg[:, :2], seg[:, 2:]
        ab = b - a
        length = np.maximum(np.linalg.norm(ab, axis=1), 1e-12)
        # a line crosses an axis-aligned square of half-side r iff the centre lies within
        # r * (|cos| + |sin|) of it; the segment's ends are capped by their own cells below
        reach = half * (np.abs(ab[:, 0]) + np.abs(ab[:, 1])) / length
        ap = centres[:, None, :] - a
        t = np.clip((ap * ab).sum(-1) / (length**2), 0.0, 1.0)
        off = ap - t[..., None] * ab
        inside_span = (t > 0) & (t < 1)
        near = np.abs(off[..., 0] * ab[:, 1] - off[..., 1] * ab[:, 0]) / length <= reach + 1e-12
        cap = (np.abs(off) <= half + 1e-12).all(-1)
        occupied |= ((near & inside_span) | cap).any(1)
    occupied |= world.inside_solid(centres)
    for cx, cy, r in world.circles:
        d = np.linalg.norm(centres - (cx, cy), axis=1)
        occupied |= np.abs(d - r) <= half * math.sqrt(2.0)
    occupied = occupied.reshape(h, w)
    img = np.where(occupied, OCCUPIED, FREE).astype(np.uint8)
    if unknown_unreachable and world.scenarios:
        free = ~occupied
        seeds = np.zeros_like(free)
        for sc in world.scenarios.values():
            col, row = int((sc.start[0] - x0) / resolution), int((sc.start[1] - y0) / resolution)
            if 0 <= row < h and 0 <= col < w and free[row, col]:
                seeds[row, col] = True
        img[free & ~_flood(free, seeds)] = UNKNOWN
    return img[::-1].copy()


def _flood(free: np.ndarray, seeds: np.ndarray) -> np.ndarray:
    """Cells of ``free`` 4-connected to ``seeds`` (vectorised wavefront, a few strides per sweep)."""
    reach = seeds & free
    while True:
        grown = reach.copy()
        for _ in range(8):  # several shifts per convergence check
            g = grown.copy()
            g[1:] |= grown[:-1]
            g[:-1] |= grown[1:]
            g[:, 1:] |= grown[:, :-1]
            g[:, :-1] |= grown[:, 1:]
            grown = g & free
        if np.array_equal(grown, reach):
            return reach
        reach = grown


def export_map(world: World, out: str | Path, resolution: float = 0.05) -> tuple[Path, Path]:
    """``export-map``: write ``<out>.yaml`` and ``<out>.pgm`` (map_server trinary); returns both paths."""
    from PIL import Image

    out = Path(out)
    yaml_path = out if out.suffix in (".yaml", ".yml") else out.with_suffix(".yaml")
    pgm_path = yaml_path.with_suffix(".pgm")
    yaml_path.parent.mkdir(parents=True, exist_ok=True)
    img = rasterise(world, resolution)
    Image.fromarray(img).save(pgm_path)
    x0, y0 = world.bounds[0], world.bounds[1]
    meta = (f"# map_server map of world {world.name!r}: python -m sfw_rl.worlds export-map\n"
            f"image: {pgm_path.name}\nmode: trinary\nresolution: {resolution:g}\n"
            f"origin: [{x0:g}, {y0:g}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    yaml_path.write_text(meta)
    return yaml_path, pgm_path

