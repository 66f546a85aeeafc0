"""Batched 2D geometry on torch tensors: nearest points, ray casts and crossing tests.

Shared by the simulator (pedestrian obstacle forces, LiDAR, wall crossings, collisions) and the planner.
Segments are ``[S, 4]`` rows (x0, y0, x1, y1), circles ``[..., K, 3]`` rows (cx, cy, r).
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

_TWO_PI = 2 * math.pi


def wrap_angle(a: Tensor) -> Tensor:
    """Wrap angles to [-pi, pi) (the SFM, the observation, the reward and the metrics all compare headings).

    Whole turns are taken off with a floor, not ``torch.remainder``: an angle already inside comes back
    bit for bit (``remainder(a + pi, 2 pi) - pi`` rounds it twice), and compiled for a CPU the floor is ~10x
    faster than remainder's vectorised fmod (0.15 vs 1.8 ns an angle, AMD EPYC Zen 5, one thread): the planner
    wraps one angle per pedestrian pair, candidate and rollout step.
    """
    return a - _TWO_PI * torch.floor((a + math.pi) * (1 / _TWO_PI))


def nearest_on_segments(points: Tensor, segments: Tensor) -> Tensor:
    """Closest point on each segment to each point: points [...,2], segments [S,4] -> [...,S,2]."""
    a = segments[:, :2]
    ab = segments[:, 2:] - a
    ap = points.unsqueeze(-2) - a
    denom = (ab * ab).sum(-1).clamp(min=1e-12)
    t = ((ap * ab).sum(-1) / denom).clamp(0.0, 1.0)
    return a + t.unsqueeze(-1) * ab


def segment_distances(points: Tensor, segments: Tensor) -> Tensor:
    """Distance from points [...,2] to each of the segments [S,4] -> [...,S]."""
    near = nearest_on_segments(points, segments)
    return torch.linalg.vector_norm(points.unsqueeze(-2) - near, dim=-1)


def distance_to_segments(points: Tensor, segments: Tensor) -> Tensor:
    """Distance from points [...,2] to the nearest of the segments [S,4] -> [...] (inf if none)."""
    if segments.shape[0] == 0:
        return torch.full(points.shape[:-1], float("inf"), dtype=points.dtype, device=points.device)
    return segment_distances(points, segments).amin(-1)


def nearest_on_circles(points: Tensor, circles: Tensor) -> Tensor:
    """Closest point on each circle boundary: points [...,2], circles [K,3] or [...,K,3] -> [...,K,2]."""
    c = circles[..., :2]
    diff = points.unsqueeze(-2) - c
    dist = torch.linalg.vector_norm(diff, dim=-1, keepdim=True).clamp(min=1e-9)
    return c + diff / dist * circles[..., 2:3]


def ray_segments(origin: Tensor, direction: Tensor, segments: Tensor, max_range: float) -> Tensor:
    """Range along rays to the first segment hit, ``max_range`` (or more) when none.

    origin [...,2] broadcast against direction [...,R,2] (unit vectors); segments [S,4] shared by every
    ray, or [...,S,4] per row (each row's own, e.g. :func:`sfw_rl.sim.lidar.segments_in_reach`) -> [...,R].
    """
    if segments.shape[-2] == 0:
        return torch.full(direction.shape[:-1], max_range, dtype=direction.dtype, device=direction.device)
    o = origin.unsqueeze(-2).unsqueeze(-2)  # [...,1,1,2]
    d = direction.unsqueeze(-2)  # [...,R,1,2]
    a = segments[..., :2]
    e = segments[..., 2:] - a  # [S,2] or [...,S,2]
    if segments.dim() > 2:  # per row: [...,1,S,2], broadcast over the rays
        a, e = a.unsqueeze(-3), e.unsqueeze(-3)
    denom = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]  # cross(d, e) [...,R,S]
    ao = a - o  # [...,1,S,2]
    t = (ao[..., 0] * e[..., 1] - ao[..., 1] * e[..., 0]) / denom  # distance along the ray
    u = (ao[..., 0] * d[..., 1] - ao[..., 1] * d[..., 0]) / denom  # position along the segment
    hit = (denom.abs() > 1e-12) & (t >= 0) & (u >= 0) & (u <= 1)
    t = torch.where(hit, t, torch.full_like(t, max_range))
    return t.amin(-1).clamp(max=max_range)


def ray_circles(origin: Tensor, direction: Tensor, circles: Tensor, mask: Tensor | None,
                max_range: float) -> Tensor:
    """Range along rays to the first circle hit. circles [...,K,3] (batched) or [K,3]; mask [...,K]."""
    if circles.shape[-2] == 0:
        return torch.full(direction.shape[:-1], max_range, dtype=direction.dtype, device=direction.device)
    oc = circles[..., :2] - origin.unsqueeze(-2)  # [...,K,2]
    proj = torch.einsum("...rd,...kd->...rk", direction, oc)  # [...,R,K]
    c2 = (oc * oc).sum(-1).unsqueeze(-2)  # [...,1,K]
    r2 = (circles[..., 2] ** 2).unsqueeze(-2)
    disc = proj * proj - c2 + r2
    sq = torch.sqrt(disc.clamp(min=0.0))
    t_near = proj - sq
    t_far = proj + sq
    t = torch.where(t_near >= 0, t_near, t_far)  # origin inside a circle: exit point (range 0 kept below)
    t = torch.where(c2 < r2, torch.zeros_like(t), t)
    valid = (disc >= 0) & (t_far >= 0)
    if mask is not None:
        valid = valid & mask.unsqueeze(-2)
    t = torch.where(valid, t, torch.full_like(t, max_range))
    return t.amin(-1).clamp(max=max_range)


def crosses_segments(p0: Tensor, p1: Tensor, segments: Tensor) -> Tensor:
    """Whether the motion p0 -> p1 ([...,2] each) crosses any segment [S,4] -> bool [...]."""
    if segments.shape[0] == 0:
        return torch.zeros(p0.shape[:-1], dtype=torch.bool, device=p0.device)
    a = segments[:, :2]
    b = segments[:, 2:]
    p0e, p1e = p0.unsqueeze(-2), p1.unsqueeze(-2)

    def cross(o: Tensor, u: Tensor, v: Tensor) -> Tensor:
        return (u[..., 0] - o[..., 0]) * (v[..., 1] - o[..., 1]) - (u[..., 1] - o[..., 1]) * (v[..., 0] - o[..., 0])

    d1 = cross(a, b, p0e)
    d2 = cross(a, b, p1e)
    d3 = cross(p0e, p1e, a)
    d4 = cross(p0e, p1e, b)
    return (((d1 > 0) != (d2 > 0)) & ((d3 > 0) != (d4 > 0)) & (d1 != d2)).any(-1)
