"""PNG pictures of worlds and scenarios, for checking a layout and its interactions by eye.

Drawn: walls and obstacles, the robot's global path (the simulator's own A*) with ticks every 5 s of a
robot driving it at the nominal 0.45 m/s, the robot's start (circle and heading arrow) and goal (green
cross), and each person's route (start dot, dashed legs to the waypoints; standing people as an X), labelled
with their start delay. The time ticks and delays together show whether people's timing makes them meet
the robot where the scenario intends. Matplotlib's Agg canvas is used directly, so no display is needed.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, FancyArrow

from sfw_rl.sim.maps import build_world_tensors
from sfw_rl.sim.path import GridPlanner, PathError
from sfw_rl.sim.world import DEFAULT_ROBOT_RADIUS, Scenario, World

from .generator import NOMINAL_SPEED, NOMINAL_START_DELAY, Polyline, nominal_drive_time

TICK_EVERY = 5.0  # s between time ticks on the global path
_PEOPLE_COLOURS = ("tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan", "tab:red",
                   "tab:gray")


def draw_map(ax: Axes, world: World) -> None:
    """Walls, box edges and circular obstacles, on equal axes limited to the world's bounds."""
    for x0, y0, x1, y1 in world.segments:
        ax.plot((x0, x1), (y0, y1), color="black", lw=1.6, solid_capstyle="round")
    for cx, cy, r in world.circles:
        ax.add_patch(Circle((cx, cy), r, color="dimgray"))
    bx0, by0, bx1, by1 = world.bounds
    ax.set_xlim(bx0, bx1)
    ax.set_ylim(by0, by1)
    ax.set_aspect("equal")
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.tick_params(labelsize=7)


def draw_scenario(ax: Axes, scenario: Scenario, planner: GridPlanner | None,
                  robot_radius: float = DEFAULT_ROBOT_RADIUS) -> None:
    """The robot's start, goal and global path, and every person's route, on a map drawn by
    :func:`draw_map`."""
    start, goal = np.asarray(scenario.start[:2]), np.asarray(scenario.goal)
    if planner is not None:
        try:
            path = Polyline(planner.plan(start, goal))
        except PathError:
            ax.text(*start, "  no global path", color="red", fontsize=8)
        else:
            ax.plot(path.points[:, 0], path.points[:, 1], color="tab:blue", lw=1.2, alpha=0.8)
            for t in np.arange(TICK_EVERY, nominal_drive_time(path.length), TICK_EVERY):
                x, y = path.at((t - NOMINAL_START_DELAY) * NOMINAL_SPEED)
                ax.plot(x, y, marker="o", ms=2.5, color="tab:blue")
                ax.annotate(f"{t:.0f}s", (x, y), xytext=(3, 3), textcoords="offset points", fontsize=6,
                            color="tab:blue")
    for i, ped in enumerate(scenario.pedestrians):
        colour = _PEOPLE_COLOURS[(i if ped.group is None else 100 + ped.group) % len(_PEOPLE_COLOURS)]
        sx, sy = ped.start
        if ped.behaviour == "static":
            ax.plot(sx, sy, marker="X", ms=9, color=colour, mec="black", mew=0.5)
            label = f"p{i}"
        else:
            route = np.asarray([ped.start, *ped.waypoints])
            if ped.cyclic and len(ped.waypoints) > 1:
                route = np.concatenate((route, route[1:2]))
            ax.plot(route[:, 0], route[:, 1], ls="--", lw=1.0, color=colour)
            ax.plot(route[1:, 0], route[1:, 1], ls="none", marker=".", ms=4, color=colour)
            ax.plot(sx, sy, marker="o", ms=6, color=colour, mec="black", mew=0.5)
            label = f"p{i} {ped.delay:.1f}s" if ped.delay else f"p{i}"
        if ped.group is not None:
            label += f" g{ped.group}"
        ax.annotate(label, (sx, sy), xytext=(4, -9), textcoords="offset points", fontsize=6, color=colour)
    yaw = scenario.start[2]
    ax.add_patch(Circle(tuple(start), robot_radius, fill=False, ec="tab:blue", lw=1.5))
    ax.add_patch(FancyArrow(start[0], start[1], 0.8 * math.cos(yaw), 0.8 * math.sin(yaw), width=0.06,
                            head_width=0.25, head_length=0.2, length_includes_head=True, color="tab:blue"))
    ax.plot(goal[0], goal[1], marker="x", ms=10, mew=2.5, color="tab:green")


def render(world: World, scenarios: Sequence[Scenario], out: str | Path,
           robot_radius: float = DEFAULT_ROBOT_RADIUS, title: str | None = None, dpi: int = 110) -> Path:
    """Write a PNG of ``scenarios`` in ``world`` (one panel each, in a grid) to ``out``; returns the path.

    With no scenarios, the bare map is drawn. ``dpi`` scales the picture (and its file size).
    """
    planner = GridPlanner(build_world_tensors(world), robot_radius)
    n = max(1, len(scenarios))
    cols = min(n, 3) if n > 1 else 1
    rows = math.ceil(n / cols)
    x0, y0, x1, y1 = world.bounds
    panel = 7.0 if n == 1 else 5.0
    aspect = (y1 - y0) / (x1 - x0)
    fig = Figure(figsize=(panel * cols, panel * aspect * rows + 0.9 * rows + 0.4), dpi=dpi)
    axes = fig.subplots(rows, cols, squeeze=False).ravel()
    for k, ax in enumerate(axes):
        if k >= n:
            ax.set_visible(False)
            continue
        draw_map(ax, world)
        if scenarios:
            sc = scenarios[k]
            draw_scenario(ax, sc, planner, robot_radius)
            head = f"{world.name} / {sc.name}: {sc.description}"
            ax.set_title("\n".join(textwrap.wrap(head, int(12 * panel))), fontsize=8)
    fig.suptitle("\n".join(textwrap.wrap(title or world.description, int(16 * panel * cols))), fontsize=10)
    fig.tight_layout()
    out = Path(out)
    if not out.suffix:  # matplotlib would add .png itself, and the path returned would not exist
        out = out.with_suffix(".png")
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    return out
