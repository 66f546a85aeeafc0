"""Command line for worlds: ``python -m sfw_rl.worlds list | check | show | show-all | sample | import-map |
export-map``.

    list [PATH ...]                        the worlds in worlds/ (or in the given files and folders) and their
                                           scenarios, with descriptions
    check [PATH ...] [--seconds S] [--no-generator] [--node-spacing M] [--node-clearance M]
                                           what the worlds' hand-made scenarios would get wrong (invalid
                                           starts, goals and routes; people who never reach a waypoint or
                                           get stuck; a layout the generator cannot draw in); status 1 if any
    show WORLD [SCENARIO] [--out FILE]     PNG of one scenario, or of all the world's scenarios in a grid
    show-all [--out-dir DIR]               PNGs of the paper's 12 test episodes and of both paper worlds
    sample [--n N] [--seed S] [--out FILE] [--world W] PNG of N generated scenarios (default: scenario=train's)
    import-map MAP.yaml --out WORLD.yaml [--scenarios FILE] [--name N] [--tolerance CELLS]
                                           a ROS map_server map (YAML + PGM/PNG) as a world file
    export-map WORLD --out MAP.yaml [--resolution M]
                                           any world as a map_server map (MAP.yaml + MAP.pgm)

Unknown worlds or scenarios, and bad map files, fail with one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

from omegaconf import OmegaConf

from sfw_rl.sim.world import WORLDS_DIR, World, WorldError, load_world

from .config import GeneratorConfig
from .generator import PAPER_EPISODES, ScenarioGenerator, scenario_config
from .mapio import export_map, import_map
from .render import render

DEFAULT_OUT_DIR = Path("outputs/worlds")
TRAIN_CONFIG = Path(__file__).resolve().parents[2] / "conf" / "scenario" / "train.yaml"


def _world_files(paths: list[Path]) -> list[Path]:
    """The world files that ``list`` reads: each folder's ``*.yaml`` files (sorted) and each file as given;
    worlds/ when none is given. A path that does not exist is a WorldError naming it."""
    files: list[Path] = []
    for path in paths or [WORLDS_DIR]:
        if path.is_dir():
            found = sorted(path.glob("*.yaml"))
            if not found:
                raise WorldError(f"{path}: no world files (*.yaml) in this folder")
            files += found
        elif path.is_file():
            files.append(path)
        else:
            raise WorldError(f"{path}: no such world file or folder")
    return files


def _loaded(paths: list[Path]) -> Iterator[World | None]:
    """Each world file of :func:`_world_files`, loaded; a file that does not load is printed as invalid, in
    its place in the listing, and given as None."""
    for path in _world_files(paths):
        try:
            yield load_world(path)
        except WorldError as e:
            print(f"{path.stem}: invalid: {e}")
            yield None


def _list(paths: list[Path]) -> int:
    status = 0
    for world in _loaded(paths):
        if world is None:
            status = 1
            continue
        x0, y0, x1, y1 = world.bounds
        print(f"{world.name}  ({x1 - x0:g} x {y1 - y0:g} m)  {world.description}")
        for name, sc in world.scenarios.items():
            print(f"  {name:<16} {len(sc.pedestrians)} people  {sc.description}")
    return status


def _check(paths: list[Path], seconds: float, generator: GeneratorConfig | None) -> int:
    from .check import check_world

    status = 0
    for world in _loaded(paths):
        if world is None:
            status = 1
            continue
        problems = check_world(world, seconds, generator is not None, generator_cfg=generator)
        if problems:
            status = 1
            print(f"{world.name}: {len(problems)} problem{'s' * (len(problems) > 1)}")
            for p in problems:
                print(f"  {p}")
        else:
            drawn = "; the generator draws scenarios in it" if generator else ""
            print(f"{world.name}: ok ({len(world.scenarios)} scenarios valid; their people follow their routes "
                  f"for {seconds:g} s{drawn})")
    return status


def _show(world_name: str, scenario: str | None, out: Path | None, dpi: int = 110) -> int:
    world = load_world(world_name)
    if scenario is None:
        chosen = list(world.scenarios.values())
    elif scenario in world.scenarios:
        chosen = [world.scenarios[scenario]]
    else:
        raise WorldError(f"{world.name}: no scenario {scenario!r} (known: {', '.join(world.scenarios)})")
    out = out or DEFAULT_OUT_DIR / (f"{world.name}_{scenario}.png" if scenario else f"{world.name}.png")
    print(render(world, chosen, out, dpi=dpi))
    return 0


def _show_all(out_dir: Path, dpi: int = 110) -> int:
    worlds = {name: load_world(name) for name in dict.fromkeys(w for w, _ in PAPER_EPISODES)}
    for world_name, scenario in PAPER_EPISODES:
        world = worlds[world_name]
        print(render(world, [world.scenario(scenario)], out_dir / f"{scenario}.png", dpi=dpi))
    for world in worlds.values():
        episodes = [world.scenario(s) for w, s in PAPER_EPISODES if w == world.name]
        print(render(world, episodes, out_dir / f"{world.name}.png", dpi=dpi))
    return 0


def _sample(n: int, seed: int, out: Path, world_name: str | None) -> int:
    cfg = scenario_config(OmegaConf.load(TRAIN_CONFIG))
    generator = cfg.generator if world_name is None else replace(cfg.generator, holdout=[])  # (no paper episodes)
    world = load_world(world_name or cfg.world)
    scenarios = ScenarioGenerator(world, generator).sample(n, seed)
    what = "training scenarios" if world_name is None else f"scenarios in {world.name}"
    print(render(world, scenarios, out, title=f"{n} generated {what}, seed {seed}"))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sfw_rl.worlds", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    lst = sub.add_parser("list", help="list worlds and their scenarios")
    lst.add_argument("paths", nargs="*", type=Path, metavar="PATH",
                     help="world files or folders of them (default: worlds/)")
    chk = sub.add_parser("check", help="find what the worlds' hand-made scenarios would get wrong")
    chk.add_argument("paths", nargs="*", type=Path, metavar="PATH",
                     help="world files or folders of them (default: worlds/)")
    chk.add_argument("--seconds", type=float, default=30.0, help="how long the people walk (robot held still)")
    chk.add_argument("--no-generator", dest="generator", action="store_false",
                     help="skip the scenario generator's probe (its roadmap can take minutes on a large map)")
    chk.add_argument("--node-spacing", type=float, default=GeneratorConfig.node_spacing, metavar="M",
                     help="the generator's roadmap spacing to probe with (scenario.generator.node_spacing)")
    chk.add_argument("--node-clearance", type=float, default=GeneratorConfig.node_clearance, metavar="M",
                     help="the generator's wall clearance to probe with (scenario.generator.node_clearance)")
    show = sub.add_parser("show", help="render a world's scenario (or all of them) to a PNG")
    show.add_argument("world", help="world name (worlds/<name>.yaml) or path to a world file")
    show.add_argument("scenario", nargs="?", help="scenario name; all scenarios when left out")
    show.add_argument("--out", type=Path,
                      help=f"PNG to write (default: {DEFAULT_OUT_DIR}/<world>[_<scenario>].png)")
    show_all = sub.add_parser("show-all", help="render the paper's 12 test episodes and its two worlds")
    show_all.add_argument("--out-dir", type=Path, default=DEFAULT_OUT_DIR, help="folder for the PNGs")
    for p in (show, show_all):
        p.add_argument("--dpi", type=int, default=110, help="picture resolution (80: about half the file size)")
    sample = sub.add_parser("sample", help="render generated training scenarios (scenario=train, the default)")
    sample.add_argument("--n", type=int, default=9, help="how many scenarios")
    sample.add_argument("--seed", type=int, default=0)
    sample.add_argument("--out", type=Path, default=DEFAULT_OUT_DIR / "generated.png", help="PNG to write")
    sample.add_argument("--world", help="a world name or file (default: the training world, its test episodes "
                                        "held out); with --seed 1, what scenario=layout draws there")
    imp = sub.add_parser("import-map", help="write a world file from a ROS map_server map (YAML + PGM/PNG)")
    imp.add_argument("map", type=Path, help="the map's YAML file (image, resolution, origin, negate, thresholds)")
    imp.add_argument("--out", type=Path, required=True, help="world file to write, e.g. worlds/<name>.yaml")
    imp.add_argument("--name", help="world name (default: the output file's stem)")
    imp.add_argument("--scenarios", type=Path,
                     help="YAML mapping of scenarios (or a world file) to put in; default: one placeholder")
    imp.add_argument("--tolerance", type=float, default=1.0, help="wall simplification error, cells")
    imp.add_argument("--min-free-area", type=float, default=1.0,
                     help="drop free pockets smaller than this, m^2")
    exp = sub.add_parser("export-map", help="write a world as a map_server map (YAML + PGM) for nav2/Gazebo")
    exp.add_argument("world", help="world name (worlds/<name>.yaml) or path to a world file")
    exp.add_argument("--out", type=Path, required=True, help="map YAML to write (the PGM goes beside it)")
    exp.add_argument("--resolution", type=float, default=0.05, help="metres per cell")
    args = parser.parse_args(argv)
    try:
        if args.command == "import-map":
            if not (0 <= args.tolerance < math.inf and 0 <= args.min_free_area < math.inf):
                raise WorldError(f"--tolerance / --min-free-area: must be finite and >= 0, got {args.tolerance:g} / "
                                 f"{args.min_free_area:g}")
            if args.out.is_dir():
                raise WorldError(f"--out: {args.out} is a folder; name the world file to write")
            print(import_map(args.map, args.out, args.name, args.tolerance, args.min_free_area,
                             scenarios=args.scenarios))
            return 0
        if args.command == "export-map":
            if not 0 < args.resolution < math.inf:
                raise WorldError(f"--resolution: must be > 0, got {args.resolution:g}")
            world = load_world(args.world)
            x0, y0, x1, y1 = world.bounds
            cells = (round((x1 - x0) / args.resolution), round((y1 - y0) / args.resolution))
            if min(cells) < 2:  # what import-map (and map_server) need back
                raise WorldError(f"--resolution: {args.resolution:g} m gives a {cells[0]} x {cells[1]} map of "
                                 f"{world.name}'s bounds; a map needs at least 2 x 2 cells")
            print(*export_map(world, args.out, args.resolution), sep="\n")
            return 0
        if args.command == "list":
            return _list(args.paths)
        if args.command == "check":
            if not 0 < args.seconds < math.inf:
                raise WorldError(f"--seconds: must be > 0, got {args.seconds:g}")
            for flag in ("node_spacing", "node_clearance"):
                if not 0 < getattr(args, flag) < math.inf:
                    raise WorldError(f"--{flag.replace('_', '-')}: must be > 0, got {getattr(args, flag):g}")
            probe = GeneratorConfig(holdout=[], node_spacing=args.node_spacing, node_clearance=args.node_clearance)
            return _check(args.paths, args.seconds, probe if args.generator else None)
        if args.command == "show":
            return _show(args.world, args.scenario, args.out, args.dpi)
        if args.command == "sample":
            try:
                return _sample(args.n, args.seed, args.out, args.world)
            except ValueError as e:  # a layout the generator cannot draw in
                raise WorldError(str(e)) from None
        return _show_all(args.out_dir, args.dpi)
    except (WorldError, KeyError) as e:
        print(f"error: {e.args[0] if e.args else e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
