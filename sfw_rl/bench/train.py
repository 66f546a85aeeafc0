"""End-to-end training throughput of ``sac_default`` (frames/s, updates/s) and the projected wall time of a run."""

from __future__ import annotations

import time
from dataclasses import dataclass

from sfw_rl.bench.timing import calls_per_second, device_sync
from sfw_rl.runs.workers import available_cores


@dataclass(frozen=True)
class RunCosts:
    """What ``bench train`` measured, per piece, to project a longer run of the same settings."""

    startup_s: float  # set-up and first batch (worker start, compilation)
    warmup_frames_per_s: float  # collection alone (warm-up batches, no updates)
    frames_per_s: float  # learning batches: collection and updates together
    update_s: float  # one update of the learner on its own (no collection beside it)
    workers: int  # collector processes, each on one thread
    eval_s: float
    baseline_s: float
    checkpoint_s: float


def startup_seconds(wall: float, loop_wall: float, first_batch_s: float) -> float:
    """Set-up and first batch of the timed run: the time before the training loop's clock started (``wall``,
    the ``Trainer``'s construction and run, less ``loop_wall``, summary.json's ``segment_wall_s``) plus the loop's
    first batch (its ``train/elapsed_s``: collector start, compilation). What follows the last batch (the
    final evaluation, the checkpoint) is not in it: the projection charges those as ``eval_s`` and
    ``checkpoint_s``. (It once subtracted ``eval_s`` from everything after the first batch instead, and went
    negative when the run's own final evaluation, in the background worker, took less than ``eval_s``.)"""
    return wall - loop_wall + first_batch_s


def project_run(costs: RunCosts, frames: int, warmup_frames: int, ratio: float, evals: int, ckpts: int,
                baseline: bool, cores: int) -> dict[str, float]:
    """Wall time of a ``frames``-frame run, in minutes. ``projected``: start-up + the warm-up frames at the
    warm-up rate + the other frames at the learning rate + evaluations, baseline and checkpoints. Two
    floors that no layout of collectors and learner beats on these cores, with the same fixed pieces and
    warm-up: ``learner_floor``, every update at the learner's own measured speed, one after another (the
    learner is one process); ``cores_floor``, the updates' CPU time and the learning frames' collection
    (``workers / warm-up rate`` core-seconds a frame: each worker busy on its core while it only collects)
    spread over all ``cores`` with no idle moment. ``background_min``: the projection with
    ``evaluation.background``'s best case, every evaluation but the final one (which the run waits for) and
    the baseline off the learner's path; they do share the cores, so a run lies between it and
    ``projected_wall_min`` (a measured 300k-frame ``sac_ratio1`` run: README "Benchmarks")."""
    warm = min(warmup_frames, frames)
    learning = frames - warm
    beside = (evals - 1) * costs.eval_s + (costs.baseline_s if baseline else 0.0)  # what a worker can take
    fixed = (costs.startup_s + warm / costs.warmup_frames_per_s + costs.eval_s + beside
             + ckpts * costs.checkpoint_s)
    updates_s = learning * ratio * costs.update_s
    collect_core_s = learning * costs.workers / costs.warmup_frames_per_s
    return {"projected_wall_min": (fixed + learning / costs.frames_per_s) / 60,
            "background_min": (fixed - beside + learning / costs.frames_per_s) / 60,
            "learner_floor_min": (fixed + updates_s) / 60,
            "cores_floor_min": (fixed + (updates_s + collect_core_s) / cores) / 60}


def bench_train(device: str = "cpu", frames: int = 4096, overrides: tuple[str, ...] = (), ratio: float | None = None,
                project_frames: int = 0) -> list[dict]:
    """End-to-end training throughput of ``sac_default`` (collector workers, replay, SAC updates) over
    ``frames`` frames: frames/s and updates/s together, between the first batch that learns and the last
    (warm-up batches, which only collect, apart), and the whole wall time including start-up (worker start,
    compilation). ``ratio``: updates per collected frame (``agent.updates_per_batch`` = ratio x
    ``collector.frames_per_batch``; default: the experiment's). ``project_frames``: also time one held-out
    evaluation, the baseline and a checkpoint, and project the wall time of a run of that many frames
    (start-up + warm-up at its rate + learning frames at the learning rate + evaluations + checkpoints)."""
    import tempfile
    from pathlib import Path

    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from sfw_rl.config import register, validate_train
    from sfw_rl.train import Trainer

    register()
    conf = Path(__file__).resolve().parents[2] / "conf"
    with initialize_config_dir(str(conf), version_base="1.3"):
        exp = OmegaConf.to_object(compose("train", overrides=["+experiment=sac_default", *overrides]))
    warm = min(exp.agent.warmup_frames, frames // 4)
    # no frame-0 evaluation: the measured stretch has none beside it, and the projection charges every one
    base = ["+experiment=sac_default", f"device={device}", f"collector.total_frames={frames}",
            f"agent.warmup_frames={warm}", f"evaluation.every_frames={10 * frames}", "evaluation.at_start=false",
            f"checkpoint_every_frames={10 * frames}", "evaluation.baseline=false", "logger=none"]
    if ratio is not None:
        base.append(f"agent.updates_per_batch={max(1, round(ratio * exp.collector.frames_per_batch))}")
    if not project_frames:  # evaluation left out: one step of one episode
        base += ["evaluation.runs=1", "evaluation.max_agent_steps=1",
                 "evaluation.episodes=[{world: paper_train, scenario: ep01}]"]
    with initialize_config_dir(str(conf), version_base="1.3"):
        dcfg = compose("train", overrides=[*base, *overrides])
    cfg = OmegaConf.to_object(dcfg)
    validate_train(cfg)  # as the training app: a typo'd --override key or rows that do not split are refused
    extra: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        trainer = Trainer(cfg, Path(tmp))
        summary = trainer.run()
        wall = time.perf_counter() - start
        if project_frames:
            # the baseline first: it pays the evaluation planner's compilation, as a run's baseline does (in
            # this process or, with evaluation.background, in the worker), so eval_s times a warm evaluation
            t = time.perf_counter()
            trainer.baseline()
            extra["baseline_s"] = time.perf_counter() - t
            t = time.perf_counter()
            trainer.evaluate()
            extra["eval_s"] = time.perf_counter() - t
            t = time.perf_counter()
            trainer.save()
            extra["checkpoint_s"] = time.perf_counter() - t
            extra["update_s"] = 1.0 / calls_per_second(trainer.update, min_time=3.0, sync=device_sync(device))
    hist = [h for h in trainer.history if "train/elapsed_s" in h]
    learning = [h for h in hist if h["train/updates"] > 0]
    first, last = (learning[0], learning[-1]) if len(learning) > 1 else (hist[0], hist[-1])
    span = max(last["train/elapsed_s"] - first["train/elapsed_s"], 1e-9)
    fps = (last["frames"] - first["frames"]) / span
    ups = (last["train/updates"] - first["train/updates"]) / span
    warm_hist = [h for h in hist if h["train/updates"] == 0]
    warm_fps = ((warm_hist[-1]["frames"] - warm_hist[0]["frames"])
                / max(warm_hist[-1]["train/elapsed_s"] - warm_hist[0]["train/elapsed_s"], 1e-9)
                if len(warm_hist) > 1 else fps)
    row = {"bench": "train", "device": device, "collector": cfg.collector.kind, "env_batch": cfg.env.batch_size,
           "workers": cfg.collector.workers, "compile": cfg.planner.compile, "agent_compile": cfg.agent.compile,
           "prediction": cfg.planner.prediction, "frames": summary["frames"], "updates": summary["updates"],
           "ratio": cfg.agent.updates_per_batch / cfg.collector.frames_per_batch, "frames_per_s": fps,
           "updates_per_s": ups, "warmup_frames_per_s": warm_fps, "wall_s": wall,
           "startup_s": startup_seconds(wall, summary["segment_wall_s"], hist[0]["train/elapsed_s"]),
           "real_time_factor": fps * cfg.env.agent_period, **extra}
    if project_frames:
        costs = RunCosts(row["startup_s"], warm_fps, fps, extra["update_s"], cfg.collector.workers, extra["eval_s"],
                         extra["baseline_s"], extra["checkpoint_s"])
        evals = project_frames // exp.evaluation.every_frames + 1  # periodic + final
        ckpts = project_frames // exp.checkpoint_every_frames + 1
        cores = available_cores()
        row |= {"project_frames": project_frames, "cores": cores,
                **project_run(costs, project_frames, exp.agent.warmup_frames, row["ratio"], evals, ckpts,
                              exp.evaluation.baseline, cores)}
        print(f"train: {fps:.0f} frames/s and {ups:.0f} updates/s at ratio {row['ratio']:.3g}; "
              f"a {project_frames}-frame run projects to {row['projected_wall_min']:.1f} min ({evals} evaluations "
              f"of {extra['eval_s']:.0f} s; {row['background_min']:.1f} min with them all but the final one beside "
              f"the learner, evaluation.background's best case); floors: the learner alone "
              f"({1 / extra['update_s']:.0f} updates/s) "
              f"{row['learner_floor_min']:.1f} min, {cores} cores never idle {row['cores_floor_min']:.1f} min",
              flush=True)
    return [row]
