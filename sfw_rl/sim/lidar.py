"""2D LiDAR: batched ray casting against walls, static circles and pedestrians, plus the agent's
min-pooled sector view."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from .geometry import ray_circles, ray_segments, segment_distances


def beam_angles(beams: int, device: torch.device | str = "cpu", dtype: torch.dtype = torch.float32) -> Tensor:
    """Beam angles in the robot frame, [-pi, pi), one every 360/beams degrees."""
    return -math.pi + torch.arange(beams, device=device, dtype=dtype) * (2 * math.pi / beams)


# how far beyond max_range a wall may lie and still be cast against: float32 rounding of a distance of a
# few metres is ~1e-6 m, so 5 cm keeps every wall a beam can hit
REACH_MARGIN = 0.05


def segments_in_reach(origin: Tensor, segments: Tensor, reach: float) -> Tensor:
    """The walls a beam from ``origin`` [B,2] can hit within ``reach``: [B,K,4] per row, K the largest count
    of segments within ``reach`` of any row (rows with fewer get their nearest others, which no beam
    reaches, so the ranges are those of casting against all of them; K = 0 when none is), or ``segments``
    [S,4] itself in a small world (under 16) or when culling would keep more than half of them.

    Why: a world holds tens of wall segments and a 3 m LiDAR sees a few, so casting every beam against
    every segment ([B,R,S] for 360 beams) was most of a scan's cost."""
    s = segments.shape[0]
    if s < 16:  # a small world: the distance test alone would cost about what it saves
        return segments
    dist = segment_distances(origin, segments)  # [B,S]
    k = int((dist <= reach).sum(-1).amax()) if dist.numel() else 0
    if 2 * k > s:
        return segments
    idx = dist.topk(k, dim=-1, largest=False, sorted=False).indices  # [B,K]
    return segments[idx]


def circles_in_reach(origin: Tensor, circles: Tensor, mask: Tensor | None, reach: float
                     ) -> tuple[Tensor, Tensor | None] | None:
    """The circles [K,3] (shared) or [B,K,3] (per row, valid where ``mask`` [B,K]) a beam from ``origin``
    [B,2] can hit within ``reach``: ``None`` when no row has one, else (circles [B,k,3], mask [B,k]) with k
    the largest count of any row (padding slots masked out), or the inputs themselves when k is more than
    half of them. Same ranges as casting against all of them, at a fraction of the [B,R,K] work:
    most pedestrians and pillars are beyond a 3 m LiDAR's reach."""
    per_row = circles if circles.dim() == 3 else circles.expand(origin.shape[0], *circles.shape)
    gap = torch.linalg.vector_norm(per_row[..., :2] - origin.unsqueeze(-2), dim=-1) - per_row[..., 2]
    near = gap <= reach if mask is None else (gap <= reach) & mask
    k = int(near.sum(-1).amax()) if near.numel() else 0
    if k == 0:
        return None
    if 2 * k > circles.shape[-2]:  # the gather would cost more than the beams it saves
        return circles, mask
    idx = torch.where(near, gap, torch.full_like(gap, float("inf"))).topk(k, dim=-1, largest=False,
                                                                          sorted=False).indices
    return per_row.gather(-2, idx.unsqueeze(-1).expand(*idx.shape, 3)), near.gather(-1, idx)


def scan(
    pose: Tensor,
    segments: Tensor,
    circles: Tensor,
    people_pos: Tensor,
    people_radius: Tensor,
    people_mask: Tensor,
    angles: Tensor,
    max_range: float,
    noise_std: float = 0.0,
    generator: torch.Generator | None = None,
) -> Tensor:
    """Ranges [B,R] from robot poses [B,3]; a beam that hits nothing reads ``max_range``. Each row casts
    only against the walls and circles within its reach (:func:`segments_in_reach`,
    :func:`circles_in_reach`): the same ranges, bit for bit, as casting against all of them."""
    world_angle = pose[:, 2:3] + angles  # [B,R]
    direction = torch.stack((torch.cos(world_angle), torch.sin(world_angle)), dim=-1)
    origin = pose[:, :2]
    reach = max_range + REACH_MARGIN
    r = ray_segments(origin, direction, segments_in_reach(origin, segments, reach), max_range)
    ped = torch.cat((people_pos, people_radius.unsqueeze(-1)), dim=-1)
    for round_things, mask in ((circles, None), (ped, people_mask)):
        near = circles_in_reach(origin, round_things, mask, reach)
        if near is not None:
            r = torch.minimum(r, ray_circles(origin, direction, near[0], near[1], max_range))
    if noise_std > 0:
        noise = torch.randn(r.shape, generator=generator, device=r.device, dtype=r.dtype) * noise_std
        hit = r < max_range
        r = torch.where(hit, (r + noise).clamp(0.0, max_range), r)
    return r


def sectors(ranges: Tensor, n_sectors: int) -> Tensor:
    """Min-pool [B,R] ranges into ``n_sectors`` equal sectors (the agent's 36 x 10 degree view)."""
    b, r = ranges.shape
    return ranges.reshape(b, n_sectors, r // n_sectors).amin(-1)


def points(pose: Tensor, ranges: Tensor, angles: Tensor, max_range: float) -> tuple[Tensor, Tensor]:
    """World-frame hit points [B,R,2] and a mask of real hits (range below ``max_range``)."""
    a = pose[:, 2:3] + angles
    xy = pose[:, None, :2] + ranges.unsqueeze(-1) * torch.stack((torch.cos(a), torch.sin(a)), dim=-1)
    return xy, ranges < max_range - 1e-6
