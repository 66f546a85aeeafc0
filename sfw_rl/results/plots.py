"""Evaluation figures: proxemics bars and paper-style trajectory plots (matplotlib, Agg backend)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sfw_rl.results.metrics import PROXEMICS_BANDS  # noqa: E402
from sfw_rl.sim.world import load_world  # noqa: E402
from sfw_rl.worlds.generator import world_file  # noqa: E402
from sfw_rl.worlds.render import draw_map  # noqa: E402

if TYPE_CHECKING:
    from sfw_rl.envs.trace import EpisodeTrace
    from sfw_rl.evaluate import WorldResult


def proxemics_chart(rows: list[dict], methods: list[str], path: Path) -> None:
    """Grouped bars: % of time in each proxemics band, averaged over all runs of each method."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    width = 0.8 / max(len(methods), 1)
    x = np.arange(len(PROXEMICS_BANDS))
    for i, me in enumerate(methods):
        vals = []
        for band in PROXEMICS_BANDS:
            v = np.array([r[f"proxemics_{band}"] for r in rows if r["method"] == me], dtype=float)
            vals.append(np.nanmean(v) if np.isfinite(v).any() else 0.0)
        ax.bar(x + i * width - 0.4 + width / 2, vals, width, label=me)
    ax.set_xticks(x, PROXEMICS_BANDS)
    ax.set_ylabel("% of time with people present")
    ax.set_title("Proxemics")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def trajectory_plots(results: list[WorldResult], episodes: list[str], out_dir: Path) -> None:
    """One figure per episode: a panel per method with the first run's robot (red) and people (blue)
    paths fading with time, the goal in green, walls in black."""
    for res in results:
        world = load_world(world_file(res.world))  # a world evaluated from a file given by path, too
        tr = res.batch.trace.map(lambda x: x.cpu().numpy())
        valid = res.batch.valid.cpu().numpy()
        methods = list(dict.fromkeys(res.methods))
        for ep in episodes:
            rows = [i for i, (n, r) in enumerate(zip(res.names, res.runs, strict=True)) if n == ep and r == 0]
            if not rows:
                continue
            fig, axes = plt.subplots(1, len(methods), figsize=(4.2 * len(methods), 4.2), squeeze=False)
            for ax, me in zip(axes[0], methods, strict=True):
                i = next(j for j in rows if res.methods[j] == me)
                _panel(ax, world, tr, valid[:, i], i, res.batch.goal[i].cpu().numpy(),
                       f"{ep} {me}: {'success' if res.batch.success[i] else 'fail'}", res.batch.scene.robot_radius)
            fig.tight_layout()
            fig.savefig(out_dir / f"traj_{ep}.png", dpi=110)
            plt.close(fig)


def _panel(ax, world, tr: EpisodeTrace, valid: np.ndarray, i: int, goal: np.ndarray, title: str,
           robot_radius: float) -> None:
    draw_map(ax, world)  # the world as the world pictures draw it; the limits follow the episode below
    ax.grid(False)
    steps = np.nonzero(valid)[0]
    pose = tr.pose[steps, i]
    n = len(steps)
    alpha = np.linspace(0.15, 1.0, max(n, 1))
    ax.scatter(pose[:, 0], pose[:, 1], c=[(0.85, 0.1, 0.1, a) for a in alpha], s=6)
    ped = tr.people_pos[steps, i]
    mask = tr.people_mask[steps, i]
    for p in range(ped.shape[1]):
        if mask[:, p].any():
            ax.scatter(ped[mask[:, p], p, 0], ped[mask[:, p], p, 1],
                       c=[(0.1, 0.3, 0.9, a) for a in alpha[mask[:, p]]], s=4)
    ax.plot(*goal, marker="x", color="green", markersize=10, mew=3)
    if n:
        ax.add_patch(plt.Circle(pose[-1, :2], robot_radius, fill=False, color=(0.85, 0.1, 0.1)))
    span = np.concatenate([pose[:, :2], goal[None]], 0) if n else goal[None]
    lo, hi = span.min(0) - 2.5, span.max(0) + 2.5
    size = max(hi - lo)
    mid = (lo + hi) / 2
    ax.set_xlim(mid[0] - size / 2, mid[0] + size / 2)
    ax.set_ylim(mid[1] - size / 2, mid[1] + size / 2)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=7)
    if not math.isfinite(size):
        ax.autoscale()
