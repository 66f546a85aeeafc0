"""Static world geometry on a device: segments, circles and a distance field, computed once per world.

The distance field (metres from each grid cell centre to the nearest wall or obstacle) serves the
global planner (occupancy inflated by the robot radius) and the SFW planner's Nav2-style costmap, so
both read one precomputed array instead of redoing geometry every step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from .geometry import distance_to_segments, nearest_on_segments, segment_distances
from .world import World


@dataclass
class WorldTensors:
    segments: Tensor  # [S, 4]
    circles: Tensor  # [K, 3]
    bounds: tuple[float, float, float, float]
    resolution: float
    origin: tuple[float, float]  # world coordinates of cell (0, 0)'s lower-left corner
    distance: Tensor  # [H, W] distance from each cell centre to the nearest obstacle, metres
    group_table: Tensor | None = None  # [G, Smax] segment indices of each wall polyline, -1 padded

    @property
    def shape(self) -> tuple[int, int]:
        return tuple(self.distance.shape)  # type: ignore[return-value]

    def cell_of(self, xy: Tensor) -> tuple[Tensor, Tensor]:
        """(row, col) indices of points [...,2]; may lie outside the grid."""
        col = torch.floor((xy[..., 0] - self.origin[0]) / self.resolution).long()
        row = torch.floor((xy[..., 1] - self.origin[1]) / self.resolution).long()
        return row, col

    def cell_centres(self) -> Tensor:
        h, w = self.shape
        dev, dt = self.distance.device, self.distance.dtype
        ys = self.origin[1] + (torch.arange(h, device=dev, dtype=dt) + 0.5) * self.resolution
        xs = self.origin[0] + (torch.arange(w, device=dev, dtype=dt) + 0.5) * self.resolution
        gy, gx = torch.meshgrid(ys, xs, indexing="ij")
        return torch.stack((gx, gy), dim=-1)

    def distance_at(self, xy: Tensor) -> Tensor:
        """Nearest-cell lookup of the distance field at points [...,2]; 0 outside the map."""
        row, col = self.cell_of(xy)
        h, w = self.shape
        inside = (row >= 0) & (row < h) & (col >= 0) & (col < w)
        d = self.distance[row.clamp(0, h - 1), col.clamp(0, w - 1)]
        return torch.where(inside, d, torch.zeros_like(d))

    def inside_bounds(self, xy: Tensor, margin: float = 0.0) -> Tensor:
        x0, y0, x1, y1 = self.bounds
        return (
            (xy[..., 0] >= x0 + margin) & (xy[..., 0] <= x1 - margin)
            & (xy[..., 1] >= y0 + margin) & (xy[..., 1] <= y1 - margin)
        )


def nearest_wall_points(points: Tensor, wt: WorldTensors) -> Tensor:
    """The nearest point of each wall polyline (or box) to each point: [...,2] -> [...,G,2]."""
    near = nearest_on_segments(points, wt.segments)  # [...,S,2]
    if wt.group_table is None:
        return near
    d = torch.linalg.vector_norm(points.unsqueeze(-2) - near, dim=-1)  # [...,S]
    table = wt.group_table
    d_g = d[..., table.clamp(min=0)]  # [...,G,Smax]
    d_g = torch.where(table >= 0, d_g, torch.full_like(d_g, float("inf")))
    best = d_g.argmin(-1)  # [...,G] position within each group's row
    seg_idx = table.clamp(min=0).expand(*best.shape, table.shape[1]).gather(-1, best.unsqueeze(-1)).squeeze(-1)
    return near.gather(-2, seg_idx.unsqueeze(-1).expand(*seg_idx.shape, 2))


def obstacle_distance(points: Tensor, segments: Tensor, circles: Tensor) -> Tensor:
    """Distance from points [...,2] to the nearest segment or circle boundary (0 inside a circle)."""
    d = distance_to_segments(points, segments)
    if circles.shape[0]:
        dc = torch.linalg.vector_norm(points.unsqueeze(-2) - circles[:, :2], dim=-1) - circles[:, 2]
        d = torch.minimum(d, dc.clamp(min=0.0).amin(-1))
    return d


_TILE = 128  # cells a side of the distance field's tiles (6.4 m at 0.05 m)


def _tiled_distance(centres: Tensor, segments: Tensor, circles: Tensor) -> Tensor:
    """:func:`obstacle_distance` of every cell centre [H,W,2] -> [H*W], a tile of cells at a time against only
    the segments and circles that can be nearest to one of its cells.

    Why: every cell against every segment costs cells x segments (an imported 100 x 75 m map: 3M cells x 785
    segments, ~3 minutes per process). Distances change by at most the tile's half-diagonal across the tile, so
    an obstacle whose distance from the tile's centre, less the half-diagonal, exceeds the nearest one's plus
    the half-diagonal is nearer to none of its cells. Dropping it leaves every cell's minimum, computed by the
    same operations on the same values, bit for bit what the full comparison gives (a 1 mm margin keeps the
    test conservative)."""
    h, w = centres.shape[:2]
    if segments.shape[0] + circles.shape[0] == 0:
        return obstacle_distance(centres.reshape(-1, 2), segments, circles)
    flat = torch.empty(h * w, dtype=centres.dtype, device=centres.device)  # flat, as before: the field is a
    out = flat.view(h, w)  # view of a 1-D tensor in every world (a compiled planner's guards see its base)
    for r0 in range(0, h, _TILE):
        for c0 in range(0, w, _TILE):
            tile = centres[r0:r0 + _TILE, c0:c0 + _TILE]
            middle = (tile[0, 0] + tile[-1, -1]) / 2
            reach = float(torch.linalg.vector_norm(tile[-1, -1] - tile[0, 0])) / 2 + 1e-3
            d_seg = segment_distances(middle, segments)  # [S]
            d_circ = (torch.linalg.vector_norm(middle - circles[:, :2], dim=-1) - circles[:, 2]).clamp(min=0.0)
            bound = torch.cat((d_seg, d_circ)).min() + 2 * reach
            out[r0:r0 + _TILE, c0:c0 + _TILE] = obstacle_distance(tile, segments[d_seg <= bound],
                                                                  circles[d_circ <= bound])
    return flat


def build_world_tensors(world: World, device: torch.device | str = "cpu", resolution: float = 0.05,
                        dtype: torch.dtype = torch.float32) -> WorldTensors:
    """Move a world's geometry to ``device`` and precompute its distance field (cached per world)."""
    key = ("tensors", str(device), resolution, dtype)
    if key in world._cache:
        return world._cache[key]
    x0, y0, x1, y1 = world.bounds
    segs = torch.as_tensor(world.segments, dtype=dtype, device=device).reshape(-1, 4)
    circles = torch.as_tensor(world.circles, dtype=dtype, device=device).reshape(-1, 3)
    w = max(1, int(round((x1 - x0) / resolution)))
    h = max(1, int(round((y1 - y0) / resolution)))
    wt = WorldTensors(segs, circles, world.bounds, resolution, (x0, y0), torch.zeros(h, w, dtype=dtype,
                                                                                      device=device))
    groups = world.segment_group if len(world.segment_group) == len(world.segments) else np.arange(len(segs))
    if len(groups):
        ids = np.unique(groups)
        width = max(int((groups == g).sum()) for g in ids)
        table = np.full((len(ids), width), -1, dtype=np.int64)
        for row, g in enumerate(ids):
            members = np.nonzero(groups == g)[0]
            table[row, : len(members)] = members
        wt.group_table = torch.as_tensor(table, device=device)
    centres = wt.cell_centres()
    distance = _tiled_distance(centres, segs, circles)
    centres = centres.reshape(-1, 2)
    if len(world.boxes):  # a box's inside is solid, not free space far from its edges
        solid = torch.as_tensor(world.inside_solid(centres.cpu().double().numpy()), device=device)
        distance = torch.where(solid, torch.zeros_like(distance), distance)
    wt.distance = distance.reshape(h, w)
    world._cache[key] = wt
    return wt
