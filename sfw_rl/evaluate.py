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
from dataclasses import dataclass, field, replace
from pathlib import Path

import hydra
import torch
from hydra.core.config_store import ConfigStore
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf
from tensordict import TensorDictBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from sfw_rl.checkpoint import CheckpointError
from sfw_rl.config import TaskConfig
from sfw_rl.constants import STATIC_BEST_WEIGHTS
from sfw_rl.envs.config import WeightsConfig
from sfw_rl.envs.rollout import EpisodeBatch, run_episodes
from sfw_rl.envs.sfw_env import EnvParts, SFWEnv
from sfw_rl.metrics import Trajectories, compute_metrics
from sfw_rl.planner.recovery import RECOVERY
from sfw_rl.policy_io import load_policy
from sfw_rl.report import write_report
from sfw_rl.sim.world import Scenario, World
from sfw_rl.worlds.generator import resolve_scenarios

METHODS = ("planner", "dwa", "sfw", "sfw_sac", "static_best")


@dataclass
class EvaluateConfig(TaskConfig):
    name: str = "evaluate"
    seed: int = 0
    device: str = "cpu"
    threads: int = 1  # torch intra-op threads (see TrainConfig.threads); 0 = torch's default
    methods: list[str] = field(default_factory=lambda: ["planner"])
    checkpoint: str | None = None  # a training run folder or checkpoint file, for sfw_sac
    runs: int = 1
    static_best: list[float] = field(default_factory=lambda: list(STATIC_BEST_WEIGHTS))  # sfw_rl/constants.py
    n_boot: int = 1000
    plots: bool = True
    suite_name: str = "custom"  # set by the suite group (e.g. suite=paper)
    plot_episodes: list[str] = field(default_factory=list)  # empty = the first four

    def validate(self) -> None:
        unknown = [m for m in self.methods if m not in METHODS]
        if unknown:
            raise ValueError(f"methods: unknown method {unknown[0]!r} (known: {', '.join(METHODS)})")
        if "sfw_sac" in self.methods and not self.checkpoint:
            raise ValueError("checkpoint: method sfw_sac needs checkpoint=<training run folder or .pt file>")
        if self.runs < 1:
            raise ValueError(f"runs: must be >= 1, got {self.runs}")
        if len(self.static_best) != 5 or any(w < 0 for w in self.static_best):
            raise ValueError(f"static_best: expected 5 weights >= 0, got {list(self.static_best)}")
        self.validate_task()


ConfigStore.instance().store(name="evaluate_schema", node=EvaluateConfig)


def method_weights(cfg: EvaluateConfig, method: str) -> torch.Tensor | None:
    """Static weights [5] of a method (None for the learned policy)."""
    sfw = list(WeightsConfig().initial)
    table = {"planner": list(cfg.planner.weights), "sfw": sfw, "dwa": sfw[:4] + [0.0],
             "static_best": list(cfg.static_best)}
    return None if method == "sfw_sac" else torch.tensor(table[method], dtype=torch.float32)


@dataclass
class WorldResult:
    world: str
    names: list[str]  # scenario name per row
    methods: list[str]  # method per row
    runs: list[int]
    batch: EpisodeBatch
    metrics: dict[str, torch.Tensor]


def evaluate_world(cfg: EvaluateConfig, world: World, scenarios: list[Scenario], policy,
                   out_dir: Path | None = None) -> WorldResult:
    names = [s.name for s in scenarios]
    rows = [(m, si, r) for m in cfg.methods for si in range(len(scenarios)) for r in range(cfg.runs)]
    env_cfg = replace(cfg.env, batch_size=len(rows))
    # the seed depends on the world only, so adding a method does not change the other methods' runs
    parts = EnvParts(world=world, scenarios=scenarios, sim=replace(cfg.sim), planner=cfg.planner, env=env_cfg,
                     reward=cfg.reward, weights=cfg.weights, seed=cfg.seed)
    recording = out_dir is not None and (cfg.record.mcap or cfg.record.rrd)
    env = SFWEnv(parts, device=cfg.device, clamp_actions=False, trace=True, trace_candidates=recording)
    row_weights = torch.zeros(len(rows), 5)
    learned = torch.zeros(len(rows), dtype=torch.bool)
    for i, (m, _, _) in enumerate(rows):
        w = method_weights(cfg, m)
        if w is None:
            learned[i] = True
        else:
            row_weights[i] = w
    row_weights, learned = row_weights.to(env.device), learned.to(env.device)

    def act(td: TensorDictBase) -> torch.Tensor:
        if policy is None or not learned.any():
            return row_weights
        with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
            a = policy(td.clone()).get("action")
        return torch.where(learned.unsqueeze(-1), a, row_weights)

    scen_idx = torch.tensor([si for _, si, _ in rows])
    # every run r of a scenario gets the same randomisation draw for all methods: reseed per world
    env.sim.generator.manual_seed(cfg.seed)
    batch = run_episodes(env, act, scen_idx)
    metrics = episode_metrics(env, batch)
    if recording:
        from sfw_rl.record import write_batch

        first_runs = [i for i, (_, _, r) in enumerate(rows) if r == 0][: cfg.record.max_episodes]
        write_batch(batch, env, out_dir / "recordings", mcap=cfg.record.mcap, rrd=cfg.record.rrd,
                    max_episodes=cfg.record.max_episodes, methods=[m for m, _, _ in rows], metrics=metrics,
                    meta={"config": OmegaConf.to_container(OmegaConf.structured(cfg))}, rows=first_runs)
    return WorldResult(world.name, [names[si] for _, si, _ in rows], [m for m, _, _ in rows],
                       [r for _, _, r in rows], batch, metrics)


def episode_metrics(env: SFWEnv, batch: EpisodeBatch) -> dict[str, torch.Tensor]:
    tr = batch.trace
    valid = batch.valid.T  # [B,T]
    t_major = lambda x: x.transpose(0, 1)  # noqa: E731 [T,B,...] -> [B,T,...]
    traj = Trajectories(
        dt=1.0 / env.parts.planner.rate_hz, valid=valid, robot_pose=t_major(tr["pose"]), robot_vel=t_major(tr["vel"]),
        robot_radius=env.sim.cfg.robot.radius, people_pos=t_major(tr["people_pos"]),
        people_vel=t_major(tr["people_vel"]), people_mask=t_major(tr["people_mask"]),
        people_radius=env.sim.state.ped_radius, goal=batch.goal, goal_tolerance=env.sim.cfg.goal_tolerance,
        time_limit=batch.time_limit, social_work=t_major(tr["social_work"]),
        wall_collision=t_major(tr["collided_wall"]), reached=batch.success, collided=batch.collision,
        recovery=t_major(tr["recovery_event"] == RECOVERY) if "recovery_event" in tr else None,
    )
    m = compute_metrics(traj)
    m["time_to_goal"] = torch.where(batch.success, batch.time, torch.full_like(batch.time, float("nan")))
    return m


def main_impl(cfg: EvaluateConfig, out_dir: Path) -> dict:
    if cfg.threads > 0:
        torch.set_num_threads(cfg.threads)
    policy = load_policy(cfg.checkpoint, cfg.device) if "sfw_sac" in cfg.methods else None
    start = time.perf_counter()
    groups = resolve_scenarios(cfg.scenario, cfg.sim.robot.radius)
    results = [evaluate_world(cfg, world, scenarios, policy, out_dir) for world, scenarios in groups]
    elapsed = time.perf_counter() - start
    summary = write_report(cfg, results, out_dir, elapsed)
    return summary


@hydra.main(version_base="1.3", config_path="../conf", config_name="evaluate")
def main(dcfg: DictConfig) -> None:
    cfg: EvaluateConfig = OmegaConf.to_object(dcfg)  # type: ignore[assignment]
    try:
        cfg.validate()
        out_dir = Path(HydraConfig.get().runtime.output_dir)
        main_impl(cfg, out_dir)
    except (ValueError, CheckpointError, KeyError) as e:
        print(f"evaluate: {e}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
