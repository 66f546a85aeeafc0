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


# two-sided 95% quantiles of Student's t for 1..10 degrees of freedom (no scipy needed)
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228)


def t_quantile_975(df: int) -> float:
    """The 0.975 quantile of Student's t with ``df`` degrees of freedom (table to 10, then a series in 1/df
    around the normal quantile, within 0.002 of the exact value)."""
    if df < 1:
        raise ValueError(f"t_quantile_975: df must be >= 1, got {df}")
    if df <= len(_T975):
        return _T975[df - 1]
    z = 1.959964
    return z + (z**3 + z) / (4 * df) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * df**2)


def seed_interval(values: Sequence[float]) -> tuple[float, float, float]:
    """Mean over seeds and its 95% Student-t interval, ``(mean, low, high)``: with 3 seeds a bootstrap has
    only 10 distinct resamples, so the seed-level interval is the classical one (wide, as it should be).
    NaNs are dropped; one value gives a zero-width interval; none gives NaNs."""
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    x = x[~np.isnan(x)]
    if x.size == 0:
        return math.nan, math.nan, math.nan
    m = float(x.mean())
    if x.size == 1:
        return m, m, m
    half = t_quantile_975(x.size - 1) * float(x.std(ddof=1)) / math.sqrt(x.size)
    return m, m - half, m + half
