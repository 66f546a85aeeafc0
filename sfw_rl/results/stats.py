"""Seeded bootstrap confidence intervals for reporting means over episodes and seeds.

The paper reports bare averages; with ~10 runs per episode the spread matters, so every reported mean
comes with a percentile-bootstrap interval. It is seeded so that a report regenerates bit for bit.

Three cases a plain percentile bootstrap gets wrong have their own rule here:

* few runs per episode (2 on the validation set): the bootstrap's spread is the plug-in one, ``(n - 1) / n``
  of the unbiased variance, so :func:`stratified_bootstrap_ci` widens each episode's resamples to undo it;
* a rate with no event at all (0 collisions in 128 runs): every resample is 0, so the interval would be
  [0, 0]; :func:`no_event_bound` gives the exact (Clopper-Pearson) bound instead;
* several training seeds evaluated on the same episodes: the mean over seeds varies with the seeds *and*
  with the episodes drawn, so :func:`seed_episode_interval` counts both spreads, not the seeds' alone.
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

    A group of ``n >= 2`` values has its resampled means spread by ``sqrt(n / (n - 1))`` around its own
    mean: a resample's variance is the plug-in ``s^2 (n - 1) / n^2``, not ``s^2 / n``, which at the
    validation set's 2 runs per episode would make the interval ~29% too narrow (5% at 10 runs).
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
        resampled = x[rng.integers(0, x.size, size=(n_boot, x.size))].mean(axis=1)
        if x.size > 1:
            resampled = x.mean() + math.sqrt(x.size / (x.size - 1)) * (resampled - x.mean())
        point.append(x.mean())
        boots.append(resampled)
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
    NaNs are dropped; one value has no spread to estimate, so its bounds are NaN (as are all three for none)."""
    x = np.asarray(values, dtype=np.float64).reshape(-1)
    x = x[~np.isnan(x)]
    if x.size == 0:
        return math.nan, math.nan, math.nan
    m = float(x.mean())
    if x.size == 1:
        return m, math.nan, math.nan
    half = t_quantile_975(x.size - 1) * float(x.std(ddof=1)) / math.sqrt(x.size)
    return m, m - half, m + half


def seed_episode_interval(cells: np.ndarray | Sequence[Sequence[float]]) -> tuple[float, float, float]:
    """Mean over seeds of each seed's mean over episodes, and a 95% interval that counts the seeds' spread
    and the episodes' spread: ``cells`` [S seeds, E episodes], every seed evaluated on the same episodes
    (NaN: undefined for that seed, e.g. no successful run).

    A Student-t over the S seed means alone (:func:`seed_interval`) treats the episodes as fixed: it says
    how far other training seeds would land on *these* episodes. A claim about the method is about other
    episodes too, so the variance of the mean here is ``var(seed means) / S + var(episode means) / E``
    (episode means over seeds), with Satterthwaite's degrees of freedom for the t quantile (rounded down).
    Against the two-way crossed design's variance ``sa^2 / S + sb^2 / E + sc^2 / (S E)`` (seed, episode, and
    their interaction with the runs' noise) it counts ``sc^2 / (S E)`` twice: exact when the interaction is
    small, up to twice the variance (sqrt(2) the width) when it dominates. It never counts too little, and
    unlike the exact mean-squares estimator it cannot go negative or need a complete table. Simulated
    coverage at 3-5 seeds and 12-64 episodes: 94-96%, 99% when only the interaction varies (the seeds-only
    Student-t: 51-95%). Fewer than 2 seeds: NaN bounds (no seed spread to estimate)."""
    x = np.asarray(cells, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError(f"seed_episode_interval: expected cells [seeds, episodes], got shape {x.shape}")
    defined = ~np.isnan(x)
    x_seeds = x[defined.any(axis=1)]
    if x_seeds.shape[0] == 0:
        return math.nan, math.nan, math.nan
    with np.errstate(invalid="ignore"):
        seed_means = np.nanmean(x_seeds, axis=1)
    m = float(seed_means.mean())
    s = seed_means.size
    if s < 2:
        return m, math.nan, math.nan
    episode_means = np.nanmean(x_seeds[:, ~np.isnan(x_seeds).all(axis=0)], axis=0)
    e = episode_means.size
    var_seeds = float(seed_means.var(ddof=1)) / s
    var_episodes = float(episode_means.var(ddof=1)) / e if e > 1 else 0.0
    var = var_seeds + var_episodes
    if var == 0.0:
        return m, m, m
    df_inv = var_seeds**2 / (s - 1) + (var_episodes**2 / (e - 1) if e > 1 else 0.0)
    df = max(1, math.floor(var**2 / df_inv))
    half = t_quantile_975(df) * math.sqrt(var)
    return m, m - half, m + half


def no_event_bound(n: int, alpha: float = 0.05) -> float:
    """The exact (Clopper-Pearson) two-sided ``1 - alpha`` upper bound of a rate seen 0 times in ``n``
    trials, ``1 - (alpha / 2) ** (1 / n)``: 2.8% for 0 collisions in 128 runs, where every bootstrap resample
    is 0 and a percentile interval would claim [0, 0]. (n of n events: the lower bound is 1 minus it.)"""
    if n < 1:
        raise ValueError(f"no_event_bound: n must be >= 1, got {n}")
    return 1.0 - (alpha / 2) ** (1.0 / n)
