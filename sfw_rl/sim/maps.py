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

from .geometry import distance_to_segments, nearest_on_segments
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
    centres = wt.cell_centres().reshape(-1, 2)
    chunks = [obstacle_distance(c, segs, circles) for c in centres.split(16384)]
    distance = torch.cat(chunks)
    if len(world.boxes):  # a box's inside is solid, not free space far from its edges
        solid = torch.as_tensor(world.inside_solid(centres.cpu().double().numpy()), device=device)
        distance = torch.where(solid, torch.zeros_like(distance), distance)
    wt.distance = distance.reshape(h, w)
    world._cache[key] = wt
    return wt
