"""Laser-marked local costmap, batched: nav2's obstacle layer + inflation layer in a rolling window.

Every row gets its own window of ``costmap_size`` x ``costmap_size`` metres (0.05 m cells) centred on its
robot, the window's origin snapped to the cell grid as nav2's rolling window is. The obstacle layer marks
the cells of the scan's hits within ``obstacle_max_range`` (the same scan the agent sees, every beam); the
inflation layer gives every cell nav2's cost of its distance to the nearest marked cell: lethal within the
inscribed radius, ``252 exp(-cost_scaling (d - inscribed))`` out to the inflation radius, 0 beyond
(:func:`sfw_rl.planner.sfw.costmap_from_distance`). The window is rebuilt from each scan, so clearing is
implicit (docs/planner.md, "Local costmap", says where this departs from nav2).

Only the part of the window a rollout can reach (``reach`` metres around the robot) gets inflated costs:
rollouts never leave it, and the distance transform is the costly part. The transform is a truncated
separable squared-distance transform out to ``k = ceil(inflation / resolution)`` cells in uint8 (float32
when compiled for a CPU without AVX-512; squared cell distances up to 121 fit): along x a 1-D distance by
doubling (log2(k) + 1 shifted minimums), along y every offset up to k; loops over shifts only, never over
rows, beams or cells.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

from sfw_rl.compiling import compile_fn

_NONE = 130  # "free cell": above every squared offset that counts (k^2 = 121), _NONE + k^2 < 256


def _doubling_steps(k: int) -> list[int]:
    """Shifts 1, 2, 4, ... plus one remainder, summing to ``k``, whose same-sign subset sums are every
    integer 0..k: min-plus steps ``d = min(d, d[x - s] + s, d[x + s] + s)`` over them give the exact 1-D
    distance (|dx| up to k) to the nearest zero of a 0 / free array, in log2(k) + 1 steps."""
    steps, total = [], 0
    while total + (total + 1) <= k:
        steps.append(total + 1)
        total += total + 1
    if total < k:
        steps.append(k - total)
    return steps


def compiled_bytes_are_fast(device: torch.device | str) -> bool:
    """Whether a compiled transform should keep the grid in uint8: on a CPU whose inductor kernels use
    512-bit vectors (AVX-512). The transform moves a byte per cell and is bound by memory traffic, so there
    bytes beat float32 4x (Zen 5, one thread, 256 rows: 1.25 against 5.5 ms). With 256-bit vectors
    (AVX2) inductor loads bytes through a partial-vector copy per tap and uint8 runs 8x slower than float32
    (35 against 4.3 ms on the same CPU with ``ATEN_CPU_CAPABILITY=avx2``; 152 against 22 ms for 1024 rows
    on a Zen 2). Other devices keep float32 (not measured). ``ATEN_CPU_CAPABILITY`` steers both this
    answer and inductor's choice of vector width."""
    return torch.device(device).type == "cpu" and torch.backends.cpu.get_cpu_capability() == "AVX512"


class LocalCostmap:
    """Builds the batched laser costmap of a planning cycle and looks costs up in it."""

    def __init__(self, size: float, resolution: float, inflation: float, inscribed: float, scaling: float,
                 obstacle_max_range: float, reach: float, device: torch.device, dtype: torch.dtype,
                 compile: bool = False):
        self.res = float(resolution)
        self.half_cells = int(round(size / (2 * resolution)))  # the nav2 window: 2 * half_cells cells a side
        self.k = int(math.ceil(inflation / resolution - 1e-9))  # kernel radius in cells
        # query region (cells around the robot's cell) that rollouts can reach, inside the window
        self.q = min(self.half_cells, int(math.ceil(reach / resolution)) + 2)
        self.obstacle_max_range = float(obstacle_max_range)
        self.device, self.dtype = device, dtype
        # cost/255 of each squared cell distance 0 .. k^2 (inf where lethal), 0 beyond: one gather per cell
        d = torch.sqrt(torch.arange(self.k * self.k + 1, dtype=torch.float64)) * resolution
        cost = 252.0 * torch.exp(-scaling * (d - inscribed)) / 255.0
        cost = torch.where(d <= inflation + 1e-9, cost, torch.zeros_like(cost))
        cost = torch.where(d <= inscribed + 1e-9, torch.full_like(cost, math.inf), cost)
        self.table = torch.cat((cost, torch.zeros(256 - cost.numel(), dtype=torch.float64))).to(device, dtype)

        # The grid's dtype (every value is an integer up to 251: exact in both): uint8, except when compiled
        # where inductor's uint8 kernels are slow (see :func:`compiled_bytes_are_fast`); then float32.
        self.grid_dtype = torch.float32 if compile and not compiled_bytes_are_fast(device) else torch.uint8
        self._transform = compile_fn(self._transform_impl, dynamic=True) if compile else self._transform_impl

    def _transform_impl(self, base: Tensor) -> Tensor:
        """Squared cell distance [B, side, side] (``grid_dtype``) of each query cell to the nearest mark of
        ``base`` [B, n, n] (0 marked, ``_NONE`` free), truncated: values above k^2 mean none within the
        kernel. Only adds, minimums, clamps and one square of values up to k + 1 (inductor has no vector byte
        multiply on AVX2, so the grid compiled there is float32; bytes hold every value here)."""
        q, k = self.q, self.k
        # pass 1, along x, on the binary marks: the 1-D distance to the nearest mark within k cells by
        # doubling, since |dx| splits into same-sign steps (``_doubling_steps``: 4 steps for k = 11 instead
        # of 2k taps); each step leaves its shift's cells out at both ends, so the query columns remain
        g = base
        for s in _doubling_steps(k):
            width = g.shape[2] - 2 * s
            g = torch.minimum(g[:, :, s:s + width], torch.minimum(g[:, :, 2 * s:], g[:, :, :width]) + s)
        g = g.clamp(max=k + 1)  # k + 1: no mark within the kernel in this row (free cells start at _NONE)
        g = (g * g).clamp(max=k * k + 1)
        # pass 2, along y, for the query rows: squared distances do not split into steps, so every offset
        dist2 = g[:, k:k + 2 * q + 1]
        for dy in range(1, k + 1):
            d2 = dy * dy
            dist2 = torch.minimum(dist2, g[:, k + dy:k + dy + 2 * q + 1] + d2)
            dist2 = torch.minimum(dist2, g[:, k - dy:k - dy + 2 * q + 1] + d2)
        return dist2

    @property
    def side(self) -> int:
        """Cells per side of the region that carries costs."""
        return 2 * self.q + 1

    def build(self, pose: Tensor, points: Tensor, mask: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """Squared cell distances to the nearest mark (``grid_dtype``, > k^2: none within the inflation radius) of
        every row's reachable region [B, side*side] (flat, row-major), and the world x, y [B,1] of its cell
        (0, 0)'s lower-left corner, from the scan's end points [B,S,2] and hit mask [B,S]. :meth:`lookup`
        turns them into costs."""
        b = pose.shape[0]
        res, q, k = self.res, self.q, self.k
        m = q + k  # marks are needed k cells beyond the query region
        n = 2 * m + 1
        # the robot's cell; the region is that cell +- q (+- m for marks)
        cx = torch.floor(pose[:, 0] / res)
        cy = torch.floor(pose[:, 1] / res)
        col = torch.floor(points[..., 0] / res) - cx.unsqueeze(-1) + m
        row = torch.floor(points[..., 1] / res) - cy.unsqueeze(-1) + m
        near = torch.linalg.vector_norm(points - pose[:, None, :2], dim=-1) <= self.obstacle_max_range
        # marks outside the nav2 window are not in the costmap
        in_window = ((col - m).abs() <= self.half_cells) & ((row - m).abs() <= self.half_cells)
        ok = mask & near & in_window & (col >= 0) & (col < n) & (row >= 0) & (row < n)
        flat = (row * n + col).long().clamp(0, n * n - 1) + torch.arange(b, device=pose.device).unsqueeze(-1) * (n * n)
        dump = b * n * n  # invalid hits land in one extra slot
        flat = torch.where(ok, flat, torch.full_like(flat, dump))
        base = torch.full((b * n * n + 1,), _NONE, dtype=self.grid_dtype, device=pose.device)
        base.index_fill_(0, flat.reshape(-1), 0)  # 0 at the marks, _NONE elsewhere
        base = base[:-1].view(b, n, n)
        cost = self._transform(base).reshape(b, -1)  # squared cell distances; costs come at lookup
        ox = ((cx - q) * res).unsqueeze(-1).to(self.dtype)
        oy = ((cy - q) * res).unsqueeze(-1).to(self.dtype)
        return cost, ox, oy

    def lookup(self, cost: Tensor, ox: Tensor, oy: Tensor, x: Tensor, y: Tensor) -> Tensor:
        """Normalised costs [B,K] (inf where lethal) at points (x, y) [B,K] of a region from :meth:`build`;
        0 outside it."""
        side = self.side
        col = torch.floor((x - ox) / self.res)
        row = torch.floor((y - oy) / self.res)
        inside = (col >= 0) & (col < side) & (row >= 0) & (row < side)
        idx = (row.clamp(0, side - 1) * side + col.clamp(0, side - 1)).long()
        c = self.table[cost.gather(1, idx).long()]
        return torch.where(inside, c, torch.zeros_like(c))
