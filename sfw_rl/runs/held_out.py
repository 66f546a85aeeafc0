"""The held-out evaluation a training run scores itself by: the validation set (or named episodes), the
metrics it logs, and the one function that runs it, shared by the training process and the background
evaluator (``runs/background_eval.py``), so both score a policy by the same code."""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import torch
from omegaconf import OmegaConf
from torchrl.envs.utils import ExplorationType, set_exploration_type

from sfw_rl.config import TrainConfig
from sfw_rl.envs.rollout import constant_weights, evaluate_episodes
from sfw_rl.envs.sfw_env import EnvParts, SFWEnv
from sfw_rl.results.metrics import aggregate
from sfw_rl.worlds.config import ScenarioConfig
from sfw_rl.worlds.generator import resolve_scenarios

# the held-out evaluation's randomisation seed: the same for every training seed, so the runs of a seed
# sweep are scored on exactly the same episodes
EVAL_SEED = 1_000_003
# metrics (sfw_rl.results.metrics names) that every held-out evaluation logs beside success, collision and return
HELD_OUT_METRICS = ("time_to_goal", "path_length", "sw_step", "person_collisions", "recoveries")
EVAL, BASELINE = "eval", "baseline_sfw"  # the two kinds of held-out evaluation, as their metrics' prefixes


def eval_parts(cfg: TrainConfig) -> list[tuple[EnvParts, torch.Tensor]]:
    """Held-out evaluation env parts per world and the scenario index of each row (scenario x runs): the
    validation set (``evaluation.scenario``), or the named ``evaluation.episodes`` when listed."""
    ev = cfg.evaluation
    refs = ScenarioConfig(source="named", world=cfg.scenario.world, episodes=list(ev.episodes)) if ev.episodes \
        else ev.scenario
    out = []
    for world, scenarios in resolve_scenarios(refs, cfg.sim.robot.radius):
        env_cfg = replace(cfg.env, batch_size=len(scenarios) * ev.runs)
        parts = EnvParts(world=world, scenarios=scenarios, sim=replace(cfg.sim), planner=cfg.planner, env=env_cfg,
                         reward=cfg.reward, weights=cfg.weights, seed=EVAL_SEED)
        out.append((parts, torch.arange(len(scenarios)).repeat_interleave(ev.runs)))
    return out


@contextlib.contextmanager
def torch_threads(n: int):
    """Run the block with ``n`` torch intra-op threads (0: leave them as they are), then restore them."""
    before = torch.get_num_threads()
    if n > 0:
        torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def actor_policy(actor) -> Callable:
    """The weight policy of a trained actor (its mean action under the evaluation's deterministic mode)."""
    return lambda td: actor(td.clone()).get("action")


def baseline_policy(cfg: TrainConfig) -> Callable:
    """The static weights the learned ones are compared with (``weights.initial``)."""
    return constant_weights(torch.tensor(cfg.weights.initial))


def held_out(cfg: TrainConfig, eval_sets: list[tuple[EnvParts, torch.Tensor]], policy, prefix: str, frames: int,
             run_dir: Path, progress: bool = True) -> dict[str, float]:
    """``policy`` on every held-out episode x run, through the evaluation app's own path
    (``evaluate_episodes``): success, collision rate and return, plus the means of
    :data:`HELD_OUT_METRICS`, keyed ``<prefix>/<metric>``; with ``record.mcap`` / ``record.rrd`` the episodes
    are also written under ``recordings/``. ``progress``: report finished episodes (off in the background
    evaluator, whose lines would cut through the training's progress bar)."""
    rec = cfg.record
    recording = rec.mcap or rec.rrd
    batches, metrics = [], []
    for parts, scenarios in eval_sets:
        env = SFWEnv(parts, device=cfg.device, trace=True, trace_candidates=recording)
        with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad(), \
                torch_threads(cfg.evaluation.threads):
            batch, m = evaluate_episodes(env, policy, scenarios, cfg.evaluation.max_agent_steps or None,
                                         progress=f"{prefix} at {frames} frames" if progress else None,
                                         progress_bar=cfg.logger.progress)
        batches.append(batch)
        metrics.append(m)
        if recording:
            from sfw_rl.record import write_batch

            write_batch(batch, run_dir / "recordings" / f"{prefix}_{frames:08d}", mcap=rec.mcap,
                        rrd=rec.rrd, max_episodes=rec.max_episodes, methods=[prefix] * len(scenarios),
                        metrics=m, meta={**OmegaConf.to_container(OmegaConf.structured(cfg)), "frames": frames})
    cat = lambda f: torch.cat([f(r).float() for r in batches])  # noqa: E731
    out = {f"{prefix}/success": cat(lambda r: r.success).mean().item(),
           f"{prefix}/collision": cat(lambda r: r.collision).mean().item(),
           f"{prefix}/return": cat(lambda r: r.episode_return).mean().item()}
    # averaged as evaluate's tables average them (results.metrics.aggregate: time, path and SW_step over the
    # successful episodes only; NaN, written as null, when there is none)
    joined = aggregate({k: torch.cat([m[k].cpu() for m in metrics]) for k in ("success", *HELD_OUT_METRICS)})
    out |= {f"{prefix}/{k}": joined[k] for k in HELD_OUT_METRICS}
    return out
