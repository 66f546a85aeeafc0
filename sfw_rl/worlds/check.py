"""What a world file's hand-made scenarios would get wrong, found before a run uses them
(``python -m sfw_rl.worlds check``).

Loading a world checks its format; a scenario can still be unfair or physically wrong in ways only geometry
and a short simulation show: a start in a wall, a pedestrian route through an obstacle, a turning point so
close to a wall that the walker never reaches it and stands there for the whole episode. Three checks, the
ones the test suite applies to the repository's worlds:

1. :func:`~sfw_rl.worlds.generator.validate_scenario` on every scenario (free starts and goals, a global
   path, people's routes in free space and across no wall, nobody on the robot or stopping on its goal);
2. :func:`route_problems`: every scenario's people walk ``seconds`` with the robot held still and ignored,
   and must not pass through a wall, must reach their first waypoint and must not stand stuck short of
   their last;
3. the scenario generator builds its roadmap in the world and draws a few scenarios, since a layout is
   often evaluated on generated scenarios (``scenario=layout``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from sfw_rl.sim.config import PeopleConfig, SimConfig
from sfw_rl.sim.geometry import crosses_segments
from sfw_rl.sim.maps import build_world_tensors
from sfw_rl.sim.path import GridPlanner, PathError
from sfw_rl.sim.simulator import Simulator
from sfw_rl.sim.world import DEFAULT_ROBOT_RADIUS, Scenario, World

from .config import GeneratorConfig
from .generator import ScenarioGenerator, split_roadmap_problems, validate_scenario

REACHED_FIRST = 0.5  # metres: a walker has reached its first waypoint (or got 1 m closer to it)
ARRIVED = 0.6  # metres from a non-cyclic walker's last waypoint that count as arrived
STUCK_WINDOW = 3.0  # seconds at the end of the rollout ...
STUCK_DISTANCE = 0.3  # ... in which a walker that has not arrived must move at least this far


def people_rollout(world: World, scenarios: Sequence[Scenario], seconds: float
                   ) -> tuple[Simulator, torch.Tensor, torch.Tensor]:
    """People's positions [B, T+1, P, 2] over ``seconds`` with the robot held still, the people ignoring it
    (so only their routes, the walls and each other move them) and robot-person contact not ending an
    episode; also whether each person ever moved across a wall segment [B, P]. All scenarios in one batch,
    randomised as at a reset."""
    cfg = SimConfig(people=PeopleConfig(robot_mode="ignore"), person_margin=float("-inf"))
    sim = Simulator(world, cfg, batch_size=len(scenarios), scenarios=list(scenarios))
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # tensors this small run fastest on one thread; a busy machine cannot stall it
    try:
        st = sim.reset(scenario=torch.arange(len(scenarios)))
        pos, crossed = [st.ped_pos.clone()], torch.zeros_like(st.ped_mask)
        for _ in range(int(round(seconds / cfg.dt))):
            before = st.ped_pos.clone()
            st = sim.step(torch.zeros(len(scenarios), 2))
            crossed |= crosses_segments(before, st.ped_pos, sim.wt.segments)
            pos.append(st.ped_pos.clone())
    finally:
        torch.set_num_threads(threads)
    return sim, torch.stack(pos, 1), crossed


def route_problems(world: World, scenarios: Sequence[Scenario], seconds: float = 30.0) -> list[str]:
    """What goes wrong with the scenarios' people over a :func:`people_rollout` of ``seconds``, one line each
    (``<scenario> p<i>: ...``): walking through a wall or off the map, a standing person moving, a walker
    that never reaches its first waypoint (nor gets 1 m closer to it), or one that stands still over the
    last 3 s short of its last waypoint. Empty when every person follows their route."""
    if not scenarios:
        return []
    sim, pos, crossed = people_rollout(world, scenarios, seconds)
    st = sim.state
    problems: list[str] = []
    tail = max(1, int(round(STUCK_WINDOW / sim.cfg.dt)))
    for b, sc in enumerate(scenarios):
        for j, ped in enumerate(sc.pedestrians):
            track = pos[b, :, j]
            where = f"{sc.name} p{j}"
            if bool(crossed[b, j]):
                problems.append(f"{where}: walks through a wall")
            if not bool(sim.wt.inside_bounds(track).all()):
                problems.append(f"{where}: leaves the map")
            if ped.behaviour == "static":
                if not torch.allclose(track, track[0]):
                    problems.append(f"{where}: should stand still but moves")
                continue
            first = st.ped_waypoints[b, j, 0]  # as jittered at the reset
            d = torch.linalg.vector_norm(track - first, dim=-1)
            if not (d.min() < REACHED_FIRST or d[-1] < d[0] - 1.0):
                problems.append(f"{where}: never gets to its first waypoint {tuple(round(float(v), 2) for v in first)}")
            last = st.ped_waypoints[b, j, int(st.ped_n_waypoints[b, j]) - 1]
            arrived = not ped.cyclic and float(torch.linalg.vector_norm(track[-1] - last)) < ARRIVED
            moved = float(torch.linalg.vector_norm(track[-tail:] - track[-tail - 1:-1], dim=-1).sum())
            if not arrived and moved <= STUCK_DISTANCE:
                at = tuple(round(float(v), 2) for v in track[-1])
                problems.append(f"{where}: stuck at {at} after {seconds:g} s (a wall in the way, or a waypoint too "
                                "close to one? keep turning points ~0.8 m off walls, docs/world-format.md)")
    return problems


def _validation_problems(world: World, scenarios: Sequence[Scenario], robot_radius: float) -> list[tuple[str, str]]:
    """(scenario name, problem) for every :func:`~sfw_rl.worlds.generator.validate_scenario` problem of
    ``scenarios`` (one A* each)."""
    if not scenarios:
        return []
    planner = GridPlanner(build_world_tensors(world), robot_radius)
    return [(s.name, p) for s in scenarios for p in validate_scenario(world, s, planner, robot_radius)]


def scenario_warnings(world: World, scenarios: Sequence[Scenario],
                      robot_radius: float = DEFAULT_ROBOT_RADIUS) -> list[str]:
    """:func:`~sfw_rl.worlds.generator.validate_scenario`'s problems with the world file's own scenarios among
    ``scenarios`` (generated ones are valid by construction), one line each naming file and scenario: what
    an evaluation prints before it runs a layout a user brought."""
    own = [s for s in scenarios if world.scenarios.get(s.name) == s]
    where = world.path or world.name
    return [f"{where}: scenarios.{name}: {p}" for name, p in _validation_problems(world, own, robot_radius)]


def _rollout_problems(world: World, scenarios: Sequence[Scenario], seconds: float,
                      no_path: set[str]) -> list[str]:
    """:func:`route_problems` of the scenarios the simulator can set up. Those the validation found without a
    global path (``no_path``) cannot be rolled out and must not hide the others'; one that fails only as
    randomised at a reset (a jittered start or goal) is said, and the rest still rolled out."""
    scenarios = [s for s in scenarios if s.name not in no_path]
    try:
        return route_problems(world, scenarios, seconds)
    except PathError:
        problems: list[str] = []
        for s in scenarios:
            try:
                problems += route_problems(world, [s], seconds)
            except PathError as e:
                problems.append(f"{s.name}: cannot be set up as randomised at a reset: {e}")
        return problems


def bounds_problems(world: World) -> list[str]:
    """Walls and obstacles that reach beyond the bounds: the robot and the people never get there (leaving
    the bounds counts as a collision), so the bounds are probably too small."""
    x0, y0, x1, y1 = world.bounds
    ends = np.unique(np.concatenate((world.segments[:, :2], world.segments[:, 2:])), axis=0)  # boxes' edges too
    circles = world.circles
    outside = ~world.inside_bounds(ends)
    problems = []
    if outside.any():
        x, y = ends[int(np.flatnonzero(outside)[0])]
        problems.append(f"bounds: {int(outside.sum())} wall or box corner(s) lie outside the bounds "
                        f"[{x0:g}, {y0:g}, {x1:g}, {y1:g}], e.g. ({x:g}, {y:g}): the bounds cut the layout")
    if len(circles):
        out = ~world.inside_bounds(circles[:, :2], circles[:, 2])  # each circle's radius as its margin
        if out.any():
            cx, cy, r = circles[int(np.flatnonzero(out)[0])]
            problems.append(f"bounds: {int(out.sum())} circle(s) reach outside the bounds, e.g. centre "
                            f"({cx:g}, {cy:g}) radius {r:g}")
    return problems


PATH_PROBLEM = "global path: "  # how a PathError's message starts (sfw_rl.sim.path): no path for the robot
def check_world(world: World, seconds: float = 30.0, generator: bool = True,
                robot_radius: float = DEFAULT_ROBOT_RADIUS, generator_cfg: GeneratorConfig | None = None) -> list[str]:
    """Every problem of ``world``'s scenarios (module docstring), one line each; empty when it is fine.
    ``generator_cfg``: the generator settings to probe with (default: the schema's, nothing held out)."""
    scenarios = list(world.scenarios.values())
    found = _validation_problems(world, scenarios, robot_radius)
    problems = [f"{name}: {p}" for name, p in found]
    no_path = {name for name, p in found if p.startswith(PATH_PROBLEM)}
    problems += _rollout_problems(world, scenarios, seconds, no_path)
    problems += bounds_problems(world)
    if generator:
        try:
            gen = ScenarioGenerator(world, generator_cfg or GeneratorConfig(holdout=[]), robot_radius)
            gen.sample(4, seed=1)
            problems += split_roadmap_problems(gen)
        except ValueError as e:
            problems.append(f"scenario generator: {e}")
    return problems
