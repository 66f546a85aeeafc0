"""Global path: 8-connected A* on an occupancy grid inflated by the robot radius, and the
pure-pursuit lookahead that picks the local waypoint.

A* runs once per episode at reset (as Nav2's planner server does), on the host, with a cache keyed by
the grid's contents and the start and goal cells, shared by every planner of the process: repeated
scenarios cost nothing, also across the fresh envs that each held-out evaluation builds. The lookahead
runs every cycle and is batched.
"""

from __future__ import annotations

import hashlib
import heapq
import math
from collections import OrderedDict

import numpy as np
import torch
from torch import Tensor

from .maps import WorldTensors
from .world import plain_point

_SQRT2 = math.sqrt(2.0)
_MOVES = [(-1, -1, _SQRT2), (-1, 0, 1.0), (-1, 1, _SQRT2), (0, -1, 1.0), (0, 1, 1.0), (1, -1, _SQRT2),
          (1, 0, 1.0), (1, 1, _SQRT2)]


# A* cell paths by (grid key, start cell, goal cell); least recently used dropped beyond the bound (~5 KB an
# entry): training resets jitter their starts, so most of their entries are never asked for again
_PATHS: OrderedDict[tuple, np.ndarray] = OrderedDict()
_PATHS_MAX = 8192


class PathError(RuntimeError):
    """No collision-free global path exists between a start and a goal."""


class GridPlanner:
    """A* over a coarse grid derived from the world's distance field."""

    def __init__(self, wt: WorldTensors, robot_radius: float, resolution: float = 0.1,
                 clearance_weight: float = 2.0, clearance_scale: float = 3.0):
        step = max(1, int(round(resolution / wt.resolution)))
        dist = wt.distance.detach().cpu().double()
        h, w = dist.shape
        h2, w2 = h // step, w // step
        # a coarse cell's clearance is the smallest clearance of the fine cells it covers
        coarse = dist[: h2 * step, : w2 * step].reshape(h2, step, w2, step).amin(dim=(1, 3))
        self.res = wt.resolution * step
        self.origin = wt.origin
        self.clear = coarse.numpy()
        self.free = self.clear > robot_radius
        penalty = clearance_weight * np.exp(-clearance_scale * np.maximum(self.clear - robot_radius, 0.0))
        self.cell_cost = 1.0 + penalty
        self.clearance_weight, self.clearance_scale = clearance_weight, clearance_scale
        # what a cached path depends on: which cells are free and what each costs (same map, radius and
        # clearance cost: same key, whichever planner built it)
        digest = hashlib.sha1(np.ascontiguousarray(self.free).tobytes())
        digest.update(np.ascontiguousarray(self.cell_cost).tobytes())
        self.grid_key = (self.free.shape, digest.hexdigest())
        self._flat: tuple[list, list] | None = None  # free cells and costs as flat lists, built on first use

    def cell(self, xy) -> tuple[int, int]:
        return (int((xy[1] - self.origin[1]) // self.res), int((xy[0] - self.origin[0]) // self.res))

    def centre(self, rc: tuple[int, int]) -> tuple[float, float]:
        return (self.origin[0] + (rc[1] + 0.5) * self.res, self.origin[1] + (rc[0] + 0.5) * self.res)

    def _nearest_free(self, rc: tuple[int, int], free: np.ndarray | None = None) -> tuple[int, int] | None:
        free = self.free if free is None else free
        h, w = free.shape
        r, c = rc
        for rad in range(0, 6):
            r0, r1, c0, c1 = max(r - rad, 0), min(r + rad + 1, h), max(c - rad, 0), min(c + rad + 1, w)
            window = free[r0:r1, c0:c1]
            if window.any():
                rr, cc = np.nonzero(window)
                k = np.argmin((rr + r0 - r) ** 2 + (cc + c0 - c) ** 2)
                return int(rr[k] + r0), int(cc[k] + c0)
        return None

    def plan(self, start, goal) -> np.ndarray:
        """Poses [N,2] from ``start`` to ``goal`` (both included exactly); raises :class:`PathError`."""
        s, g = self.cell(start), self.cell(goal)
        key = (self.grid_key, s, g)
        cells = _PATHS.get(key)
        if cells is None:
            cells = _PATHS[key] = self._astar(s, g, start, goal)
            if len(_PATHS) > _PATHS_MAX:
                _PATHS.popitem(last=False)
        else:
            _PATHS.move_to_end(key)
        pts = np.array([self.centre(tuple(rc)) for rc in cells], dtype=np.float64)
        pts[0], pts[-1] = start[:2], goal[:2]
        return pts

    def plan_around(self, start, goal, points: np.ndarray, robot_radius: float, reach: float = 1.0) -> np.ndarray:
        """:meth:`plan` on this grid with the obstacle ``points`` [K,2] (e.g. the laser's hits) added: cells
        within ``robot_radius`` of a point are blocked and the clearance cost counts the points too (within
        ``reach``). Not cached: the points change every time. Raises :class:`PathError`."""
        free, cost = self.free, self.cell_cost
        if len(points):
            h, w = self.free.shape
            n = int(math.ceil(reach / self.res))
            off = np.arange(-n, n + 1)
            rc = np.floor((np.asarray(points)[:, ::-1] - np.asarray(self.origin)[::-1]) / self.res).astype(np.int64)
            rr = (rc[:, 0, None, None] + off[None, :, None]).repeat(len(off), 2)
            cc = (rc[:, 1, None, None] + off[None, None, :]).repeat(len(off), 1)
            cy = self.origin[1] + (rr + 0.5) * self.res
            cx = self.origin[0] + (cc + 0.5) * self.res
            d = np.hypot(cx - np.asarray(points)[:, 0, None, None], cy - np.asarray(points)[:, 1, None, None])
            ok = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w) & (d <= reach)
            clear = self.clear.copy()
            np.minimum.at(clear, (rr[ok], cc[ok]), d[ok])
            free = clear > robot_radius
            penalty = self.clearance_weight * np.exp(-self.clearance_scale * np.maximum(clear - robot_radius, 0.0))
            cost = 1.0 + penalty
        cells = self._astar(self.cell(start), self.cell(goal), start, goal, free, cost)
        pts = np.array([self.centre(tuple(rc)) for rc in cells], dtype=np.float64)
        pts[0], pts[-1] = start[:2], goal[:2]
        return pts

    def _astar(self, s, g, start, goal, free: np.ndarray | None = None, cost: np.ndarray | None = None
               ) -> np.ndarray:
        free = self.free if free is None else free
        cost = self.cell_cost if cost is None else cost
        fs, fg = self._nearest_free(s, free), self._nearest_free(g, free)
        if fs is None or fg is None:
            which = "start" if fs is None else "goal"
            where = plain_point(np.asarray(start if fs is None else goal)[:2], 2)
            raise PathError(f"global path: {which} {where} "
                            "has no free cell nearby")
        h, w = self.free.shape
        gr, gc = fg
        # flat Python lists, not numpy: the search reads one cell at a time, and a list index costs a fraction
        # of a numpy scalar access (same doubles, same heap order, so the same path)
        if free is self.free and cost is self.cell_cost:
            if self._flat is None:
                self._flat = (self.free.ravel().tolist(), self.cell_cost.ravel().tolist())
            is_free, cell_cost = self._flat
        else:
            is_free, cell_cost = free.ravel().tolist(), cost.ravel().tolist()
        best = [math.inf] * (h * w)
        parent = [-1] * (h * w)
        best[fs[0] * w + fs[1]] = 0.0
        heap = [(0.0, 0.0, fs[0], fs[1])]
        pop, push, hypot = heapq.heappop, heapq.heappush, math.hypot
        while heap:
            _, gcost, r, c = pop(heap)
            if r == gr and c == gc:
                break
            here = r * w + c
            if gcost > best[here]:
                continue
            for dr, dc, step in _MOVES:
                nr, nc = r + dr, c + dc
                if 0 <= nr < h and 0 <= nc < w:
                    there = nr * w + nc
                    if not is_free[there]:
                        continue
                    if dr and dc and not (is_free[here + dc] and is_free[there - dc]):
                        continue  # no corner cutting
                    ng = gcost + step * cell_cost[there]
                    if ng < best[there]:
                        best[there] = ng
                        parent[there] = here
                        push(heap, (ng + hypot(nr - gr, nc - gc), ng, nr, nc))
        goal_index = gr * w + gc
        if not math.isfinite(best[goal_index]):
            raise PathError(f"global path: no collision-free path from {plain_point(start[:2], 2)} "
                            f"to {plain_point(goal[:2], 2)}")
        cells = [fg]
        idx = parent[goal_index]
        while idx >= 0:
            cells.append((idx // w, idx % w))
            idx = parent[idx]
        cells.reverse()
        return np.asarray(cells, dtype=np.int64)


def pad_paths(paths: list[np.ndarray], device, dtype=torch.float32) -> tuple[Tensor, Tensor]:
    """Stack variable-length paths into [B,N,2] (padded with the last pose) and lengths [B]."""
    n = max(len(p) for p in paths)
    out = np.empty((len(paths), n, 2))
    for i, p in enumerate(paths):
        out[i, : len(p)] = p
        out[i, len(p):] = p[-1]
    lengths = torch.tensor([len(p) for p in paths], device=device)
    return torch.as_tensor(out, dtype=dtype, device=device), lengths


def lookahead(pos: Tensor, path: Tensor, length: Tensor, progress: Tensor, tolerance: float,
              window: int = 80) -> tuple[Tensor, Tensor]:
    """Local waypoint [B,2] and updated progress index [B] (docs/model.md section 2, local waypoint).

    The farthest path pose (at or after ``progress``) within ``tolerance`` of the robot, then forward to
    the first pose at or beyond ``tolerance``; with no pose within range, the nearest pose ahead.
    ``progress`` only moves forward, and only poses within ``window`` indices of it are considered, so
    a path that folds back on itself is not short-cut through a wall.
    """
    b, n, _ = path.shape
    idx = torch.arange(n, device=path.device)
    ahead = (idx >= progress.unsqueeze(-1)) & (idx < length.unsqueeze(-1)) & (idx < progress.unsqueeze(-1) + window)
    d = torch.linalg.vector_norm(path - pos.unsqueeze(1), dim=-1)
    within = ahead & (d <= tolerance)
    far = torch.where(within, idx, torch.full_like(idx, -1)).amax(-1)
    nearest = torch.where(ahead, d, torch.full_like(d, float("inf"))).argmin(-1)
    has = far >= 0
    base = torch.where(has, far, nearest)
    beyond = ahead & (idx > base.unsqueeze(-1)) & (d >= tolerance)
    first_beyond = torch.where(beyond, idx, torch.full_like(idx, n)).amin(-1)
    wp_idx = torch.where(has, torch.minimum(first_beyond, length - 1), nearest)
    new_progress = torch.maximum(progress, nearest)
    wp = path.gather(1, wp_idx.view(b, 1, 1).expand(b, 1, 2)).squeeze(1)
    return wp, new_progress
