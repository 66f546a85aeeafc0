"""Paired differences between methods evaluated on the same episodes.

``evaluate`` gives run r of an episode the same randomisation draw for every method, so two methods can
be compared run by run: the difference of each run's outcome, averaged per episode, then over episodes.
Pairing removes the episode-to-episode spread that two separate intervals both carry (a hard episode is
hard for every method), so a difference can be resolved where the two methods' intervals overlap.

The interval resamples the episodes (each with its mean difference over its runs): it asks whether the
method would stay ahead on other episodes like these, which is the question a claim about a method
answers. That is wider than the table's average-row interval when there are several runs per episode
(that one resamples the runs within the same episodes). For several training seeds the mean of their
differences gets an interval over seeds and episodes together (:func:`seed_episode_interval`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from sfw_rl.results.stats import bootstrap_ci, seed_episode_interval

EpisodeDifferences = dict[str, dict[str, dict[tuple[str, str], float]]]


def episode_differences(rows: Sequence[dict], reference: str, keys: Sequence[tuple[str, float]]
                        ) -> EpisodeDifferences:
    """``{method: {key: {(world, episode): mean difference}}}`` of ``method - reference`` for every other
    method in ``rows``.

    ``rows``: one dict per run with ``world``, ``episode``, ``method``, ``run`` and the metric ``keys``
    (key, scale). A run counts where both methods have it and both values are defined (not NaN); an
    episode with no such run is left out."""
    index = {(r["world"], r["episode"], r["run"], r["method"]): r for r in rows}
    methods = list(dict.fromkeys(r["method"] for r in rows))
    if reference not in methods:
        raise ValueError(f"compare_to: {reference!r} was not evaluated (methods: {', '.join(methods)})")
    ref_runs = [(key[:3], r) for key, r in index.items() if key[3] == reference]  # ((world, episode, run), row)
    out: EpisodeDifferences = {}
    for method in (m for m in methods if m != reference):
        out[method] = {}
        for key, scale in keys:
            by_episode: dict[tuple[str, str], list[float]] = {}
            for (world, episode, run), ref in ref_runs:
                mine = index.get((world, episode, run, method))
                a, b = (math.nan if mine is None else float(mine[key])), float(ref[key])
                if not (math.isnan(a) or math.isnan(b)):
                    by_episode.setdefault((world, episode), []).append(scale * (a - b))
            out[method][key] = {ep: sum(d) / len(d) for ep, d in by_episode.items()}
    return out


def paired_differences(episode_diffs: EpisodeDifferences, n_boot: int, seed: int
                       ) -> dict[str, dict[str, tuple[float, float, float]]]:
    """``{method: {key: (mean, low, high)}}``: the mean over episodes of each episode's difference
    (:func:`episode_differences`) and its 95% bootstrap interval over those episodes (:func:`bootstrap_ci`)."""
    return {method: {key: bootstrap_ci(list(per_episode.values()), n_boot=n_boot, seed=seed)
                     for key, per_episode in diffs.items()}
            for method, diffs in episode_diffs.items()}


def seed_differences(episode_diffs: EpisodeDifferences, keys: Sequence[str]
                     ) -> dict[str, dict[str, tuple[float, float, float]]]:
    """For every method run once per training seed (``name@0``, ``name@1``, ...; two or more): the mean over
    seeds of each seed's paired difference, keyed ``name (n seeds)``, with the 95% interval over seeds
    and episodes (:func:`seed_episode_interval`: the seeds share the episodes, so both spreads count)."""
    by_base: dict[str, list[dict]] = {}
    for method, diffs in episode_diffs.items():
        base, at, k = method.partition("@")
        if at and k.isdigit():
            by_base.setdefault(base, []).append(diffs)
    out = {}
    for base, seeds in by_base.items():
        if len(seeds) < 2:
            continue
        out[f"{base} ({len(seeds)} seeds)"] = {}
        for key in keys:
            episodes = list(dict.fromkeys(ep for d in seeds for ep in d[key]))
            cells = [[d[key].get(ep, math.nan) for ep in episodes] for d in seeds]
            out[f"{base} ({len(seeds)} seeds)"][key] = seed_episode_interval(cells)
    return out
