"""Evaluate planners and policies: ``python -m sfw_rl.evaluate planner=sfw scenario=<name>`` for one
scenario, or ``python -m sfw_rl.evaluate suite=paper methods=[dwa,sfw,sfw_sac] checkpoint=<run> runs=10``
for the paper's table.

All methods, scenarios and runs of one world run as rows of one batched env (each row its own weights),
so a whole suite is a handful of tensor programs. Results: a per-episode table (Markdown and CSV) with an
average row and 95% bootstrap intervals, a proxemics bar chart and trajectory plots, in the run folder.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import hydra
import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException
from tensordict import TensorDictBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from sfw_rl.baselines import StallRule, oracle_choice
from sfw_rl.config import METHODS, ORACLE, EvaluateConfig, register, user_message
from sfw_rl.constants import DWA_WEIGHTS, SFW_WEIGHTS
from sfw_rl.envs.config import WeightsConfig
from sfw_rl.envs.rollout import EpisodeBatch, evaluate_episodes
from sfw_rl.envs.sfw_env import EnvParts, SFWEnv
from sfw_rl.results.report import write_report
from sfw_rl.runs.checkpoint import CheckpointError
from sfw_rl.runs.logging_utils import echo_stdout_to
from sfw_rl.runs.policy_io import OBSERVATION_ENV_KEYS, load_policy_and_config
from sfw_rl.runs.run_folder import discard_run_dir, refuse_report_overwrite
from sfw_rl.sim.path import PathError
from sfw_rl.sim.simulator import check_world_scenarios_reachable
from sfw_rl.sim.world import DEFAULT_ROBOT_RADIUS, Scenario, World, world_file_key
from sfw_rl.worlds.check import scenario_warnings
from sfw_rl.worlds.config import ScenarioConfig
from sfw_rl.worlds.generator import resolve_scenarios, scenario_config

register()
__all__ = ["METHODS", "EvaluateConfig", "evaluate_world", "main_impl"]  # the schema lives in config.py


def method_weights(cfg: EvaluateConfig, method: str, grid_index: int = -1) -> torch.Tensor | None:
    """Static weights [5] of a method (None for the state-dependent ones: the learned policy, the stall rule)."""
    if method in ("sfw_sac", "stall_rule"):
        return None
    if method == ORACLE:
        return torch.tensor(cfg.oracle_grid[grid_index], dtype=torch.float32)
    table = {"planner": list(cfg.planner.weights), "sfw": list(SFW_WEIGHTS), "dwa": list(DWA_WEIGHTS),
             "static_best": list(cfg.static_best)}
    return torch.tensor(table[method], dtype=torch.float32)


@dataclass
class WorldResult:
    world: str
    names: list[str]  # scenario name per row
    methods: list[str]  # method per row
    runs: list[int]
    batch: EpisodeBatch
    metrics: dict[str, torch.Tensor]


def sac_label(k: int, n: int) -> str:
    """The method name of policy ``k`` of ``n`` (``sfw_sac`` alone, ``sfw_sac@k`` for several seeds)."""
    return "sfw_sac" if n == 1 else f"sfw_sac@{k}"


def evaluate_world(cfg: EvaluateConfig, world: World, scenarios: list[Scenario], policies: list | None,
                   out_dir: Path | None = None) -> WorldResult:
    policies = policies or []
    # (method, scenario, run, k): k is the oracle's grid index (oracle_static runs every grid set, then keeps
    # one per scenario) or the policy index of sfw_sac, -1 otherwise
    many = {ORACLE: range(len(cfg.oracle_grid)), "sfw_sac": range(len(policies))}
    rows = [(m, si, r, k) for m in cfg.methods for si in range(len(scenarios)) for r in range(cfg.runs)
            for k in many.get(m, (-1,))]
    env_cfg = replace(cfg.env, batch_size=len(rows))
    parts = EnvParts(world=world, scenarios=scenarios, sim=replace(cfg.sim), planner=cfg.planner, env=env_cfg,
                     reward=cfg.reward, weights=cfg.weights, seed=cfg.seed)
    recording = out_dir is not None and (cfg.record.mcap or cfg.record.rrd)
    env = SFWEnv(parts, device=cfg.device, clamp_actions=False, trace=True, trace_candidates=recording)
    row_weights = torch.zeros(len(rows), 5)
    for i, (m, _, _, k) in enumerate(rows):
        w = method_weights(cfg, m, k)
        if w is not None:
            row_weights[i] = w
    row_weights = row_weights.to(env.device)
    ruled = torch.tensor([m == "stall_rule" for m, *_ in rows], device=env.device)
    learned = [torch.tensor([m == "sfw_sac" and k == j for m, _, _, k in rows], device=env.device)
               for j in range(len(policies))]
    rule = StallRule(cfg.stall_rule, env) if bool(ruled.any()) else None

    def act(td: TensorDictBase) -> torch.Tensor:
        w = row_weights
        if rule is not None:
            w = torch.where(ruled.unsqueeze(-1), rule(td), w)
        for policy, mine in zip(policies, learned, strict=True):
            with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
                a = policy(td.clone()).get("action")
            w = torch.where(mine.unsqueeze(-1), a, w)
        return w

    scen_idx = torch.tensor([si for _, si, _, _ in rows])
    # paired: run r of a scenario starts from the same randomisation draw for every method (and every
    # oracle grid set), and the draws depend on the seed and the scenarios only, not on the methods listed
    draw = torch.tensor([si * cfg.runs + r for _, si, r, _ in rows])
    env.sim.generator.manual_seed(cfg.seed)
    batch, metrics = evaluate_episodes(env, act, scen_idx, draw=draw, progress=f"{world.name}: {len(rows)} episodes")
    keep = torch.arange(len(rows))
    if ORACLE in cfg.methods:  # the oracle's rows: the chosen grid set of each scenario
        grid = torch.tensor([k for *_, k in rows])
        oracle = torch.tensor([m == ORACLE for m, *_ in rows])
        chosen = oracle_choice(batch.success[oracle].cpu(), batch.time[oracle].cpu(), scen_idx[oracle],
                               grid[oracle], len(cfg.oracle_grid))
        mask = ~oracle
        mask[oracle.nonzero().squeeze(-1)[chosen]] = True
        keep = mask.nonzero().squeeze(-1)
        batch = batch.select(keep)
        metrics = {k: v[keep.to(v.device)] for k, v in metrics.items()}
        rows = [rows[i] for i in keep.tolist()]
    label = lambda m, k: sac_label(k, len(policies)) if m == "sfw_sac" else m  # noqa: E731
    if recording:
        from sfw_rl.record import write_batch

        first_runs = [i for i, (_, _, r, _) in enumerate(rows) if r == 0][: cfg.record.max_episodes]
        write_batch(batch, out_dir / "recordings", mcap=cfg.record.mcap, rrd=cfg.record.rrd,
                    max_episodes=cfg.record.max_episodes, methods=[label(m, k) for m, _, _, k in rows],
                    metrics=metrics,
                    meta=OmegaConf.to_container(OmegaConf.structured(cfg)), rows=first_runs)
    return WorldResult(world.name, batch.names, [label(m, k) for m, _, _, k in rows],
                       [r for _, _, r, _ in rows], batch, metrics)


def shared_draws(evaluated: ScenarioConfig, trained: dict, robot_radius: float = DEFAULT_ROBOT_RADIUS) -> list[str]:
    """Where the evaluated set shares scenarios with the sets a checkpoint was trained or selected on.

    Generated scenario i depends only on (world, generator settings, seed, i), so two sets with the same
    world, settings and seed share their first min(n, m) scenarios. For a layout of one's own that is easy to
    hit: the validation set (seed 1, 64) is the first half of ``scenario=layout`` (seed 1, 128) once the run
    validated in that layout, and a score on scenarios best.pt was chosen on is optimistic."""
    radius = ((trained.get("sim") or {}).get("robot") or {}).get("radius", DEFAULT_ROBOT_RADIUS)
    if float(radius) != float(robot_radius):  # the robot's radius shapes the draws too (the set's cache key)
        return []
    evaluation = trained.get("evaluation") or {}
    try:
        now = scenario_config(evaluated)
        sets = [("training set", scenario_config(trained["scenario"]))] if "scenario" in trained else []
        if "scenario" in evaluation and not evaluation.get("episodes"):
            sets.append(("validation set, on which its best.pt was chosen", scenario_config(evaluation["scenario"])))
    except (ValueError, KeyError, TypeError, OmegaConfBaseException):  # a config from another version
        return []
    out = []
    for label, then in sets:
        if (now.source == then.source == "generator" and now.seed == then.seed and now.generator == then.generator
                and world_file_key(now.world) == world_file_key(then.world)):
            shared = min(now.num_scenarios, then.num_scenarios)
            out.append(f"the first {shared} of these {now.num_scenarios} generated scenarios are the checkpoint's "
                       f"{label} (the same world, generator settings and seed {now.seed}): a score on them is "
                       "optimistic; another scenario.seed draws a disjoint set")
    return out


def adopt_policy_observation(cfg: EvaluateConfig, trained: dict, quiet: bool = False) -> None:
    """Build the env the way the policy was trained: its weight ranges and initial weights (the previous
    weights it observes at a reset, and their normalisation) and the env settings its observation depends
    on. Static methods are unaffected (their weights are not clamped to the ranges)."""
    changed = []
    if "weights" in trained:
        w = WeightsConfig(**{k: list(v) for k, v in trained["weights"].items()})
        if w != cfg.weights:
            changed.append("weights (the action ranges and initial weights: weights.low/high/initial)")
            cfg.weights = w
    env = trained.get("env", {})
    for key in OBSERVATION_ENV_KEYS:
        value = env.get(key, False if key == "observe_motion" else getattr(cfg.env, key))
        if value != getattr(cfg.env, key):
            changed.append(f"env.{key}")
            setattr(cfg.env, key, type(getattr(cfg.env, key))(value))
    if changed and not quiet:
        print(f"evaluate: note: sfw_sac runs with its checkpoint's {', '.join(changed)}, the ones it was trained "
              "with, in place of this config's (as intended; the static methods' weights are not affected)",
              file=sys.stderr)


def main_impl(cfg: EvaluateConfig, out_dir: Path) -> dict:
    if cfg.threads > 0:
        torch.set_num_threads(cfg.threads)
    policies = []
    if "sfw_sac" in cfg.methods:
        loaded = [load_policy_and_config(p, cfg.device) for p in cfg.policy_paths()]
        policies = [actor for actor, _ in loaded]
        adopt_policy_observation(cfg, loaded[0][1])
        shared = [line for _, trained in loaded for line in shared_draws(cfg.scenario, trained, cfg.sim.robot.radius)]
        for line in dict.fromkeys(shared):  # once each, however many checkpoints share it
            print(f"evaluate: note: {line}", file=sys.stderr)
        for path, (_, trained) in zip(cfg.policy_paths()[1:], loaded[1:], strict=True):
            other = replace(cfg, weights=replace(cfg.weights), env=replace(cfg.env))
            adopt_policy_observation(other, trained, quiet=True)
            if other.weights != cfg.weights or other.env != cfg.env:
                raise ValueError(f"checkpoints: {path} was trained with other weight ranges or observation "
                                 f"settings than {cfg.policy_paths()[0]}; evaluate them in separate runs")
    start = time.perf_counter()
    notes: list[str] = []  # e.g. doors too narrow for generated scenarios (kept with a set read from disk)
    groups = resolve_scenarios(cfg.scenario, cfg.sim.robot.radius, notes=notes)
    for world, scenarios in groups:  # a walled-off goal of a world file: refused before any episode runs
        check_world_scenarios_reachable(world, scenarios, cfg.sim)
        notes += scenario_warnings(world, scenarios, cfg.sim.robot.radius)  # runs, but says what is off
    for line in notes:
        print(f"evaluate: warning: {line} (python -m sfw_rl.worlds check)", file=sys.stderr)
    names = [sc.name for _, scenarios in groups for sc in scenarios]
    unknown = [e for e in cfg.plot_episodes if e not in names]
    if unknown:  # refused now, not discovered as a missing plot once every episode has run
        shown = ", ".join(names[:6]) + (", ..." if len(names) > 6 else "")
        raise ValueError(f"plot_episodes: {unknown[0]!r} is not an evaluated episode (these are: {shown}); name "
                         "evaluated ones, or plot_episodes=[] for none")
    results = [evaluate_world(cfg, world, scenarios, policies, out_dir) for world, scenarios in groups]
    elapsed = time.perf_counter() - start
    summary = write_report(cfg, results, out_dir, elapsed)
    if cfg.record.mcap or cfg.record.rrd:
        folder = out_dir / "recordings"
        files = sorted(folder.glob("*.mcap")) + sorted(folder.glob("*.rrd"))
        print(f"recordings: {folder} ({len(files)} files; open one with python -m sfw_rl.view <file>.mcap --spawn)")
    return summary


@hydra.main(version_base="1.3", config_path="../conf", config_name="evaluate")
def main(dcfg: DictConfig) -> None:
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    try:
        refuse_report_overwrite(out_dir)  # before anything is written (a run-start callback kept .hydra/ off it)
    except CheckpointError as e:  # the folder is someone's: nothing in it is removed
        print(f"evaluate: {e}", file=sys.stderr)
        sys.exit(2)
    try:
        cfg: EvaluateConfig = OmegaConf.to_object(dcfg)  # type: ignore[assignment]
        cfg.validate()
        with echo_stdout_to(out_dir / "evaluate.log"):  # the folder keeps the report the run printed
            main_impl(cfg, out_dir)
    except (ValueError, CheckpointError, KeyError, PathError, OmegaConfBaseException) as e:
        discard_run_dir(out_dir)  # refused input leaves no folder of Hydra's files behind
        print(f"evaluate: {user_message(e)}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
