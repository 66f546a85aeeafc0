"""Evaluation figures: proxemics bars and paper-style trajectory plots (matplotlib, Agg backend)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

from sfw_rl.results.metrics import PROXEMICS_BANDS  # noqa: E402
from sfw_rl.sim.world import load_world  # noqa: E402
from sfw_rl.worlds.generator import world_file  # noqa: E402
from sfw_rl.worlds.render import draw_map  # noqa: E402

if TYPE_CHECKING:
    from sfw_rl.envs.trace import EpisodeTrace
    from sfw_rl.evaluate import WorldResult


ROBOT, PEOPLE = (0.85, 0.1, 0.1), (0.1, 0.3, 0.9)  # the trajectory plots' colours


def png_path(out: str, default_name: str) -> Path:
    """Where a plot app's ``--out`` puts the figure: inside a folder (one that exists, or a name ending in
    ``/``, made now) under ``default_name``; a name without a suffix gets the ``.png`` matplotlib would add
    (so the path printed is the file written)."""
    path = Path(out)
    if out.endswith(("/", "\\")) or path.is_dir():
        path.mkdir(parents=True, exist_ok=True)
        return path / default_name
    return path if path.suffix else path.with_suffix(".png")


def proxemics_chart(rows: list[dict], methods: list[str], path: Path) -> None:
    """Grouped bars: % of time in each proxemics band, averaged over all runs of each method."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    width = 0.8 / max(len(methods), 1)
    x = np.arange(len(PROXEMICS_BANDS))
    for i, me in enumerate(methods):
        vals = []
        for band in PROXEMICS_BANDS:
            v = np.array([r[f"proxemics_{band}"] for r in rows if r["method"] == me], dtype=float)
            vals.append(np.nanmean(v) if np.isfinite(v).any() else np.nan)  # no data: no bar, not a 0 % one
        ax.bar(x + i * width - 0.4 + width / 2, vals, width, label=me)
    ax.set_xticks(x, PROXEMICS_BANDS)
    ax.set_ylabel("% of time with people present")
    ax.set_title("Proxemics")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def outcome(batch, i: int) -> str:
    """An episode's end in one word, as the report's columns name it."""
    if bool(batch.success[i]):
        return "success"
    if bool(batch.collision[i]):
        return "collision"
    return "timeout" if bool(batch.timeout[i]) else "fail"


def trajectory_plots(results: list[WorldResult], episodes: list[str], out_dir: Path) -> None:
    """One figure per episode: a panel per method with the first run's robot (red, start a triangle, the
    footprint at the end) and people (blue, each person's body at the end) paths fading with time, the goal
    in green, walls in black; every panel of a figure on the same axes, so the methods compare by eye."""
    for res in results:
        world = load_world(world_file(res.world))  # a world evaluated from a file given by path, too
        tr = res.batch.trace.map(lambda x: x.cpu().numpy())
        valid = res.batch.valid.cpu().numpy()
        radius = res.batch.people_radius.cpu().numpy()
        methods = list(dict.fromkeys(res.methods))
        for ep in episodes:
            rows = [i for i, (n, r) in enumerate(zip(res.names, res.runs, strict=True)) if n == ep and r == 0]
            if not rows:
                continue
            fig, axes = plt.subplots(1, len(methods), figsize=(4.2 * len(methods), 4.6), squeeze=False)
            panels = [next(j for j in rows if res.methods[j] == me) for me in methods]
            limits = _limits(world, tr, valid, panels, res.batch.goal.cpu().numpy())
            for k, (ax, me, i) in enumerate(zip(axes[0], methods, panels, strict=True)):
                _panel(ax, world, tr, valid[:, i], i, res.batch.goal[i].cpu().numpy(),
                       f"{ep} {me}: {outcome(res.batch, i)}", res.batch.scene.robot_radius, radius[i], limits)
                if k == 0:
                    ax.set_ylabel("y [m]", fontsize=8)
            handles = [Line2D([], [], color=ROBOT, marker="o", ls="", markersize=4, label="robot (fading: earlier)"),
                       Line2D([], [], color=ROBOT, marker="^", ls="", markersize=6, label="robot start"),
                       Line2D([], [], color=PEOPLE, marker="o", ls="", markersize=4, label="people (fading: earlier)"),
                       Line2D([], [], color="green", marker="x", ls="", markersize=7, mew=2, label="goal")]
            fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=7, frameon=False)
            fig.tight_layout(rect=(0, 0.06, 1, 1))
            fig.savefig(out_dir / f"traj_{ep}.png", dpi=110)
            plt.close(fig)



def _limits(world, tr: EpisodeTrace, valid: np.ndarray, panels: list[int], goals: np.ndarray
            ) -> tuple[float, float, float, float] | None:
    """One square view for every panel of a figure: all the panels' robot paths, goals and people, 2.5 m
    around them, inside the world's bounds (people walking far off do not shrink the robot's part)."""
    pts = []
    for i in panels:
        steps = np.nonzero(valid[:, i])[0]
        pts += [tr.pose[steps, i, :2], goals[i][None]]
        people = tr.people_pos[steps, i][tr.people_mask[steps, i]]
        pts.append(people.reshape(-1, 2))
    span = np.concatenate(pts, 0)
    span = span[np.isfinite(span).all(1)]
    if not len(span):
        return None
    x0, y0, x1, y1 = world.bounds
    lo = np.maximum(span.min(0) - 2.5, (x0, y0))
    hi = np.minimum(span.max(0) + 2.5, (x1, y1))
    size = max(hi - lo)
    mid = (lo + hi) / 2
    return mid[0] - size / 2, mid[0] + size / 2, mid[1] - size / 2, mid[1] + size / 2


def _panel(ax, world, tr: EpisodeTrace, valid: np.ndarray, i: int, goal: np.ndarray, title: str,
           robot_radius: float, people_radius: np.ndarray, limits: tuple[float, float, float, float] | None
           ) -> None:
    draw_map(ax, world)  # the world as the world pictures draw it; the limits follow the episode below
    ax.grid(False)
    steps = np.nonzero(valid)[0]
    pose = tr.pose[steps, i]
    n = len(steps)
    alpha = np.linspace(0.15, 1.0, max(n, 1))
    ax.scatter(pose[:, 0], pose[:, 1], c=[(*ROBOT, a) for a in alpha], s=6)
    ped = tr.people_pos[steps, i]
    mask = tr.people_mask[steps, i]
    for p in range(ped.shape[1]):
        seen = mask[:, p]
        if seen.any():
            ax.scatter(ped[seen, p, 0], ped[seen, p, 1], c=[(*PEOPLE, a) for a in alpha[seen]], s=4)
            last = ped[np.flatnonzero(seen)[-1], p]  # the body where the person was last (standing: always)
            ax.add_patch(plt.Circle(last, float(people_radius[p]), fill=False, color=PEOPLE, lw=0.8))
    ax.plot(*goal, marker="x", color="green", markersize=10, mew=3)
    if n:
        ax.plot(pose[0, 0], pose[0, 1], marker="^", color=ROBOT, markersize=7, ls="")
        ax.add_patch(plt.Circle(pose[-1, :2], robot_radius, fill=False, color=ROBOT))
    if limits is None:
        ax.autoscale()
    else:
        ax.set_xlim(*limits[:2])
        ax.set_ylim(*limits[2:])
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x [m]", fontsize=8)
    ax.tick_params(labelsize=7)
