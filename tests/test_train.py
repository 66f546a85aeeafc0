"""The training app end to end: smoke run, checkpoint, evaluation, sweeps through two launchers."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from sfw_rl.runs.checkpoint import load_checkpoint
from sfw_rl.runs.policy_io import load_policy
from sfw_rl.sweep_summary import main as sweep_main

pytestmark = pytest.mark.integration  # subprocess runs of the apps: see pyproject markers

ROOT = Path(__file__).resolve().parents[1]


def run_train(tmp_path: Path, *overrides: str, timeout: int = 240) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT), HYDRA_FULL_ERROR="0")
    return subprocess.run([sys.executable, "-m", "sfw_rl.train", *overrides], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_smoke_trains_checkpoints_and_evaluates(tmp_path):
    out = tmp_path / "run"
    # 100 frames are not a whole number of 32-frame batches: the collector gets 128 (what it would collect
    # anyway), so TorchRL has no "not exactly divisible" warning to print
    r = run_train(tmp_path, "+experiment=smoke", "collector.total_frames=100", f"hydra.run.dir={out}")
    assert r.returncode == 0, r.stderr[-3000:]
    assert "not exactly divisible" not in r.stderr, r.stderr[-3000:]
    # the collector workers fork from the fork server, which has imported the app they re-run as __mp_main__:
    # runpy's warning about that is silenced there (sfw_rl/runs/fork_server_preload.py)
    assert "found in sys.modules" not in r.stderr, r.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    # smoke: 4 batches of 4 rows x 8 steps; 2 updates per batch once the 64-frame warm-up is reached (3 batches)
    assert summary["frames"] == 128 and summary["updates"] == 6
    state = load_checkpoint(out / "checkpoints")
    assert (state["frames"], state["updates"], state["buffer_size"]) == (128, 6, 128)
    # 2 evaluation episodes x 1 run: success is 0, 1/2 or 1, and the summary is the last evaluation's
    assert summary["eval/success"] in (0.0, 0.5, 1.0)
    final = json.loads(state["history"])[-1]
    assert final["frames"] == 128 and final["eval/return"] == pytest.approx(summary["eval/return"])
    assert summary["baseline_sfw/return"] != summary["eval/return"]
    # the held-out evaluation is evaluate's path: the same metric names, averaged as evaluate's tables
    # (time, path and SW over the successful episodes: null, strict JSON, when none succeeded)
    for prefix in ("eval", "baseline_sfw"):
        assert summary[f"{prefix}/recoveries"] >= 0 and summary[f"{prefix}/person_collisions"] >= 0
        succeeded = summary[f"{prefix}/success"] > 0
        for key in ("time_to_goal", "path_length", "sw_step"):
            assert (summary[f"{prefix}/{key}"] is None) == (not succeeded), (prefix, key)
    assert "NaN" not in (out / "summary.json").read_text()
    assert "checkpoint:" in r.stdout and "run folder:" in r.stdout
    # the final save rewrites the periodic one at the same frame count: one line for both
    assert r.stdout.count("checkpoint at 128 frames") == 1, r.stdout[-2000:]
    # and the run folder keeps what the run printed
    log = (out / "train.log").read_text()
    assert "checkpoint at 128 frames" in log and f"run folder: {out}" in log and "evaluation: " in log
    best = load_checkpoint(out / "checkpoints" / "best.pt")
    assert best["frames"] in (64, 128)
    load_policy(out / "checkpoints" / "best.pt")
    logs = list((out / "logs").rglob("*.csv"))
    names = {str(p.relative_to(p.parents[1] if p.parent.name != "scalars" else p.parent)) for p in logs}
    assert {"eval/success.csv", "loss_qvalue.csv", "train/reward.csv"} <= names, names


@pytest.mark.parametrize("launcher", ["joblib", "submitit_local"])
def test_multirun_sweep_over_social_coefficient(tmp_path, launcher, capsys):
    sweep = tmp_path / "sweep"
    extra = ["hydra.launcher.n_jobs=2"] if launcher == "joblib" else ["hydra.launcher.timeout_min=10"]
    r = run_train(tmp_path, "-m", "+experiment=smoke", "reward.c_s=1.0,5.0", f"hydra/launcher={launcher}",
                  f"hydra.sweep.dir={sweep}", "evaluation.baseline=false", "evaluation.background=true", *extra,
                  timeout=700)  # submitit jobs host the evaluation worker; joblib's fall back to in-process
    assert r.returncode == 0, r.stderr[-3000:]
    summaries = sorted(sweep.rglob("summary.json"))
    assert len(summaries) == 2, [str(p) for p in sweep.rglob("*")][:50]
    folders = {p.parent for p in summaries}
    assert len(folders) == 2
    seen = {}
    for p in summaries:
        run = p.parent
        c_s = yaml.safe_load((run / ".hydra" / "config.yaml").read_text())["reward"]["c_s"]
        assert f"reward.c_s={c_s}" in run.name  # the folder names its own swept value
        state = load_checkpoint(run / "checkpoints")
        assert yaml.safe_load(state["_config"])["reward"]["c_s"] == c_s  # and the run trained with it
        summary = json.loads(p.read_text())
        assert summary["frames"] == 128 and summary["updates"] == 6 and "eval/return" in summary
        assert state["frames"] == 128
        seen[c_s] = summary
    assert sorted(seen) == [1.0, 5.0]
    # the sweep summary ranks the two jobs by their final validation success, then (their rewards differ) time
    # to goal, named by the swept value; a tie is said, not resolved by the returns' different scales
    def key(c):
        t = seen[c]["eval/time_to_goal"]
        return (seen[c]["eval/success"], -(math.inf if t is None or math.isnan(t) else t))

    assert sweep_main([str(sweep)]) == 0
    printed = capsys.readouterr().out
    if key(1.0) == key(5.0):
        assert "no best (validation): 2 jobs tie at" in printed
    else:
        assert f"best (validation): reward.c_s={max(seen, key=key)}  (" in printed
    for c_s, summary in seen.items():
        assert (f"| reward.c_s={c_s} | {100 * summary['eval/success']:.1f} | {summary['eval/return']:.2f} | "
                in printed)


def test_unknown_key_fails_before_any_work(tmp_path):
    out = tmp_path / "bad"
    r = run_train(tmp_path, "+experiment=smoke", "reward.c_x=1", f"hydra.run.dir={out}")
    assert r.returncode != 0
    assert "c_x" in r.stderr
    assert not out.exists()


def test_wrong_type_fails_with_the_key(tmp_path):
    r = run_train(tmp_path, "+experiment=smoke", "agent.lr=fast", f"hydra.run.dir={tmp_path / 'bad'}")
    assert r.returncode != 0 and "agent.lr" in r.stderr


def _compile_in_worker(results) -> None:
    """A worker's first compilation (what a collector worker's compiled planner does)."""
    import torch

    results.put(torch.compile(lambda x: x * 2 + 1)(torch.ones(3)).tolist())


def test_workers_fork_from_a_clean_server_even_after_torch_compile():
    """torch.compile sets the global start method to fork; a worker forked from this (compiled, threaded)
    process would inherit inductor's compile pool without its threads and hang on its first compilation.
    Workers come from the fork server instead, which never compiled, and compile there."""
    import multiprocessing as mp

    import torch

    from sfw_rl.runs.workers import use_worker_start_method, worker_context

    torch.compile(lambda x: x * 2 + 1, dynamic=True)(torch.ones(3))
    assert use_worker_start_method() == "forkserver" == mp.get_start_method()
    ctx = worker_context()
    results = ctx.Queue()
    proc = ctx.Process(target=_compile_in_worker, args=(results,))
    proc.start()
    proc.join(timeout=600)
    if proc.is_alive():  # hung: do not leave it behind
        proc.kill()
    assert proc.exitcode == 0
    assert results.get(timeout=5) == [3.0, 3.0, 3.0]


def test_status_line_without_a_progress_bar():
    from sfw_rl.train import status_line

    line = status_line(20224, 80000, {"train/fps": 95.2, "train/updates": 4800, "train/elapsed_s": 212.3,
                                      "train/success": 0.62}, {"eval/success": 0.8125})
    assert line == ("train: frames 20224/80000 | 95 frames/s | updates 4800 | elapsed 212 s | train success 0.62 | "
                    "last eval success 0.812")
    assert status_line(0, 10, {}, {}) == "train: frames 0/10 | 0 frames/s | updates 0 | elapsed 0 s"


@pytest.mark.parametrize("kind", ["multi_async", "multi_sync"])
def test_learner_threads_hold_beside_multi_collectors(tmp_path, kind):
    """``learner_threads`` is the learner's torch thread count while its collector workers run and after
    they stop: TorchRL's multi collectors would otherwise cut it to (threads - workers), at least 1, and
    hand back a count of their own at shutdown."""
    import torch
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from sfw_rl.config import register
    from sfw_rl.train import Trainer

    register()
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        cfg = OmegaConf.to_object(compose("train", overrides=[
            "+experiment=smoke", f"collector.kind={kind}", "collector.workers=1", "threads=1", "learner_threads=2",
            # the evaluations on one thread: two threads on cores the other tests keep busy spend ~100 s
            # waiting for each other in the planner's elementwise ops (what this test checks is the learner)
            "evaluation.baseline=false", "evaluation.every_frames=1000", "evaluation.threads=1", "logger=none"]))
    previous = torch.get_num_threads()
    try:
        trainer = Trainer(cfg, tmp_path / "run")
        seen = []
        learn = trainer.learn

        def spy(*args, **kwargs):
            seen.append(torch.get_num_threads())
            return learn(*args, **kwargs)

        trainer.learn = spy
        trainer.run()
        assert seen == [2, 2, 2, 2]  # 128 frames in batches of 32
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(previous)


def test_evaluation_threads_apply_to_the_evaluation_only_and_change_no_metric(tmp_path):
    """``evaluation.threads`` is the torch thread count while a held-out evaluation runs (its env, planner
    and policy), the learner's own count before and after, and the metrics are those of one thread."""
    import torch
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from sfw_rl.config import register
    from sfw_rl.envs import rollout
    from sfw_rl.train import Trainer

    register()
    previous = torch.get_num_threads()
    results = {}
    try:
        for threads in (1, 2):
            with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
                cfg = OmegaConf.to_object(compose("train", overrides=[
                    "+experiment=smoke", "learner_threads=1", f"evaluation.threads={threads}",
                    "evaluation.max_agent_steps=90", "logger=none"]))
            trainer = Trainer(cfg, tmp_path / f"run{threads}")
            seen = []
            run_episodes = rollout.run_episodes

            def spy(*args, seen=seen, run_episodes=run_episodes, **kwargs):
                seen.append(torch.get_num_threads())
                return run_episodes(*args, **kwargs)

            rollout.run_episodes = spy
            try:
                results[threads] = trainer.evaluate()
            finally:
                rollout.run_episodes = run_episodes
            assert seen == [threads] and torch.get_num_threads() == 1
        assert results[1]["eval/success"] > 0  # the episodes ran to their goals, so every metric is a number
        assert json.dumps(results[1]) == json.dumps(results[2])
    finally:
        torch.set_num_threads(previous)
