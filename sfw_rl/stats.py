"""Seeded bootstrap confidence intervals for reporting means over episodes and seeds.

The paper reports bare averages; with ~10 runs per episode the spread matters, so every reported mean
comes with a percentile-bootstrap interval. It is seeded so that a report regenerates bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch


def bootstrap_ci(
    values: torch.Tensor | np.ndarray | Sequence[float],
    n_boot: int = 1000,
    seed: int = 0,
    alpha: float = 0.05,
) -> tuple[float, float, float]:
    """Sample mean of ``values`` [n] and its percentile-bootstrap ``1 - alpha`` interval.

    NaNs are dropped first (they mark undefined per-episode metrics, e.g. time to goal of a failed run).
    All ``n_boot`` resamples are drawn at once from ``numpy.random.default_rng(seed)``, so the result
    depends only on the data and the seed. Returns ``(mean, low, high)``; all NaN when no value is left.
    """
    if n_boot < 1:
        raise ValueError(f"bootstrap_ci: n_boot must be >= 1, got {n_boot}")
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"bootstrap_ci: alpha must be in (0, 1), got {alpha}")
    if isinstance(values, torch.Tensor):
        values = values.detach().cpu().double().numpy()
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    x = x[~np.isnan(x)]
    if x.size == 0:
        return math.nan, math.nan, math.nan
    rng = np.random.default_rng(seed)
    means = x[rng.integers(0, x.size, size=(n_boot, x.size))].mean(axis=1)
    low, high = np.quantile(means, [alpha / 2, 1 - alpha / 2])
    return float(x.mean()), float(low), float(high)


def stratified_bootstrap_ci(
    groups: Sequence[torch.Tensor | np.ndarray | Sequence[float]],
    n_boot: int = 1000,
    seed: int = 0,
    alpha: float = 0.05,
) -> tuple[float, float, float]:
    """Mean over groups of each group's mean (the paper's average row: the mean of per-episode means), and
    its percentile-bootstrap interval with runs resampled within each group.

    Resampling inside each episode keeps the estimator the same as the point estimate, so the interval
    always describes the number it is printed beside. Empty groups (all NaN) are left out, as the table
    leaves out an episode whose metric is undefined ('-').
    """
    if n_boot < 1:
        raise ValueError(f"stratified_bootstrap_ci: n_boot must be >= 1, got {n_boot}")
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"stratified_bootstrap_ci: alpha must be in (0, 1), got {alpha}")
    rng = np.random.default_rng(seed)
    point, boots = [], []
    for g in groups:
        x = g.detach().cpu().double().numpy() if isinstance(g, torch.Tensor) else np.asarray(g, dtype=np.float64)
        x = x.reshape(-1)
        x = x[~np.isnan(x)]
        if x.size == 0:
            continue
        point.append(x.mean())
        boots.append(x[rng.integers(0, x.size, size=(n_boot, x.size))].mean(axis=1))
    if not point:
        return math.nan, math.nan, math.nan
    means = np.stack(boots).mean(axis=0)
    low, high = np.quantile(means, [alpha / 2, 1 - alpha / 2])
    return float(np.mean(point)), float(low), float(high)
