"""Cost of recording: ``python -m sfw_rl.bench record`` (per step) or ``... record --eval`` (whole evaluation).

:func:`run` reports, on synthetic episodes, what each recording stage costs per simulation step:
streaming MCAP writes (``write_step``, including the final index), reading the file back, and the
MCAP -> Rerun conversion. Each figure is the best of ``repeats`` runs, in milliseconds per step, so that
it reflects the code and not a busy machine.

:func:`run_eval_overhead` answers the question that matters for a run: how much slower does an
evaluation get when it records? It times real ``run_episodes`` calls on the default world, once without
any trace and once with candidate tracing plus :func:`~sfw_rl.record.from_batch.write_batch`.
"""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from sfw_rl.bench.timing import best_seconds
from sfw_rl.constants import SFW_WEIGHTS
from sfw_rl.record.episode import EpisodeRecord, StepRecord
from sfw_rl.record.mcap_reader import read_episode
from sfw_rl.record.mcap_writer import McapEpisodeWriter, write_episode
from sfw_rl.record.rerun_writer import write_rrd
from sfw_rl.testing.episodes import synthetic_episode

if TYPE_CHECKING:  # the env stack (torchrl) is imported only when the evaluation benchmark runs
    from sfw_rl.envs.rollout import EpisodeBatch
    from sfw_rl.envs.sfw_env import SFWEnv


def _stream(record: EpisodeRecord, steps: list[StepRecord], path: Path) -> None:
    """The streaming writer alone: ``steps`` (the record's step records) are built before the clock starts."""
    with McapEpisodeWriter(path, record.meta, record.scene()) as writer:
        for step in steps:
            writer.write_step(step)
        writer.close(record.metrics)


def run(steps: int = 500, repeats: int = 3) -> dict[str, float]:
    """ms/step of each recording stage for a ``steps``-long episode (3 people, 360 beams, 44 candidates)."""
    record = synthetic_episode(T=steps)
    with tempfile.TemporaryDirectory() as tmp:
        mcap, rrd = Path(tmp) / "episode.mcap", Path(tmp) / "episode.rrd"
        step_records = [record.step_record(i) for i in range(record.num_steps)]
        stream_s = best_seconds(lambda: _stream(record, step_records, mcap), repeats, warmup=False)
        read_s = best_seconds(lambda: read_episode(mcap), repeats, warmup=False)
        rrd_s = best_seconds(lambda: write_rrd(record, rrd), repeats, warmup=False)
        return {
            "steps": float(steps),
            "mcap_write_ms_per_step": 1e3 * stream_s / steps,
            "mcap_read_ms_per_step": 1e3 * read_s / steps,
            "rrd_convert_ms_per_step": 1e3 * rrd_s / steps,
            "mcap_to_rrd_ms_per_step": 1e3 * (read_s + rrd_s) / steps,
            "mcap_kib_per_step": mcap.stat().st_size / 1024 / steps,
            "rrd_kib_per_step": rrd.stat().st_size / 1024 / steps,
        }


def _rollout_env(batch_size: int, trace: bool, trace_candidates: bool) -> SFWEnv:
    from sfw_rl.envs.config import EnvConfig
    from sfw_rl.envs.sfw_env import EnvParts, SFWEnv
    from sfw_rl.sim.world import load_world

    parts = EnvParts(world=load_world("default"), env=EnvConfig(batch_size=batch_size))
    return SFWEnv(parts, trace=trace, trace_candidates=trace_candidates, clamp_actions=False)


def _rollout(env: SFWEnv, agent_steps: int) -> EpisodeBatch:
    """One ``run_episodes`` with the static SFW weights, every row its own scenario, same seed each time."""
    import torch

    from sfw_rl.envs.rollout import constant_weights, run_episodes

    env.sim.generator.manual_seed(0)
    policy = constant_weights(torch.tensor(SFW_WEIGHTS))
    scenario = torch.arange(env.batch_size[0]) % len(env.sim.bank)
    return run_episodes(env, policy, scenario, max_agent_steps=agent_steps)


def run_eval_overhead(batch_size: int = 4, agent_steps: int = 20, repeats: int = 3, threads: int | None = 1
                      ) -> dict[str, float]:
    """Wall time of an evaluation rollout without trace vs. with candidate tracing and MCAP + RRD output.

    Every row is written (``max_episodes=batch_size``), the worst case: a real evaluation batches many
    more rows than the 12 it records, so the env part grows while the writing stays fixed. ``trace=True``
    alone is timed too, because evaluation traces anyway for its metrics, and the MCAP write with the
    whole candidate grid and without candidates, to show what the fans cost. Configurations run
    interleaved, ``repeats`` rounds after a short warm-up (first calls pay for allocations), and each
    figure is the fastest round. ``threads`` sets torch's intra-op threads for the run (None: leave them):
    on a shared, oversubscribed machine two spinning OpenMP threads made a rollout 30x slower than one,
    which drowns the recording cost in noise. The load average is reported alongside.
    """
    import torch

    from sfw_rl.record.from_batch import episode_records, recording_name, write_batch

    previous_threads = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(threads)
    try:
        envs = {
            "plain": _rollout_env(batch_size, trace=False, trace_candidates=False),
            "trace": _rollout_env(batch_size, trace=True, trace_candidates=False),
            "trace_candidates": _rollout_env(batch_size, trace=True, trace_candidates=True),
        }
        for env in envs.values():
            _rollout(env, 2)
        env = envs["trace_candidates"]
        times: dict[str, list[float]] = {}
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp)
            writes = {
                "write_mcap_s": lambda b: write_batch(b, out / "default", max_episodes=batch_size),
                "write_rrd_s": lambda b: write_batch(b, out / "default", mcap=False, rrd=True,
                                                     max_episodes=batch_size),
                "write_mcap_all_candidates_s": lambda b: write_batch(b, out / "all", max_episodes=batch_size,
                                                                     max_candidates=None),
                "write_mcap_without_candidates_s": lambda b: [
                    write_episode(out / f"{recording_name(r)}.mcap", replace(r, candidates=None, candidate_costs=None))
                    for r in episode_records(b)
                ],
            }
            for _ in range(repeats):  # interleaved rounds, not best_seconds per configuration: see above
                for name, each in envs.items():
                    start = time.perf_counter()
                    batch = _rollout(each, agent_steps)
                    times.setdefault(f"rollout_{name}_s", []).append(time.perf_counter() - start)
                for name, write in writes.items():
                    start = time.perf_counter()
                    write(batch)
                    times.setdefault(name, []).append(time.perf_counter() - start)
            mcap_kib = sum(p.stat().st_size for p in (out / "default").glob("*.mcap")) / 1024
    finally:
        torch.set_num_threads(previous_threads)
    best = {name: min(values) for name, values in times.items()}
    steps = float(batch.valid.sum())

    def slowdown(write_s: float, baseline: str) -> float:
        return 100.0 * ((best["rollout_trace_candidates_s"] + write_s + best["write_rrd_s"]) / best[baseline] - 1.0)

    result = {
        "batch_size": float(batch_size),
        "agent_steps": float(agent_steps),
        "recorded_steps": steps,
        "torch_threads": float(torch.get_num_threads() if threads is None else threads),
        "load_average_1min": os.getloadavg()[0],
        **best,
        "mcap_ms_per_step": 1e3 * best["write_mcap_s"] / steps,
        "mcap_kib_per_step": mcap_kib / steps,
        "slowdown_pct": slowdown(best["write_mcap_s"], "rollout_plain_s"),
        "slowdown_vs_trace_pct": slowdown(best["write_mcap_s"], "rollout_trace_s"),
        "slowdown_all_candidates_pct": slowdown(best["write_mcap_all_candidates_s"], "rollout_plain_s"),
    }
    print(f"recording slows the evaluation by {result['slowdown_pct']:.1f}% ({result['slowdown_vs_trace_pct']:.1f}% "
          f"over trace=True alone, {result['slowdown_all_candidates_pct']:.1f}% with every candidate drawn; "
          f"load average {result['load_average_1min']:.2f})")
    return result

