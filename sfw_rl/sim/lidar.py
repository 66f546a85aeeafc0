"""2D LiDAR: batched ray casting against walls, static circles and pedestrians, plus the agent's
min-pooled sector view."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from .geometry import ray_circles, ray_segments


def beam_angles(beams: int, device: torch.device | str = "cpu", dtype: torch.dtype = torch.float32) -> Tensor:
    """Beam angles in the robot frame, [-pi, pi), one every 360/beams degrees."""
    return -math.pi + torch.arange(beams, device=device, dtype=dtype) * (2 * math.pi / beams)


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
    """Ranges [B,R] from robot poses [B,3]; a beam that hits nothing reads ``max_range``."""
    world_angle = pose[:, 2:3] + angles  # [B,R]
    direction = torch.stack((torch.cos(world_angle), torch.sin(world_angle)), dim=-1)
    origin = pose[:, :2]
    r = ray_segments(origin, direction, segments, max_range)
    if circles.shape[0]:
        r = torch.minimum(r, ray_circles(origin, direction, circles, None, max_range))
    if people_pos.shape[1]:
        ped = torch.cat((people_pos, people_radius.unsqueeze(-1)), dim=-1)
        r = torch.minimum(r, ray_circles(origin, direction, ped, people_mask, max_range))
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
