"""``evaluation.background``: held-out evaluations in a worker process score each actor snapshot exactly as
the training process would, change nothing the learner does, and survive a kill through the checkpoint."""

import contextlib
import json
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from torch import nn

from sfw_rl.agent.sac import actor_net
from sfw_rl.config import register
from sfw_rl.runs.background_eval import BackgroundEvalError, BackgroundEvaluator, EvalTask
from sfw_rl.runs.checkpoint import load_checkpoint
from sfw_rl.runs.held_out import BASELINE, EVAL
from sfw_rl.train import Trainer

ROOT = Path(__file__).resolve().parents[1]
SMOKE = ["+experiment=smoke", "collector.kind=single", "logger=none"]


def config(*overrides: str):
    register()
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        return OmegaConf.to_object(compose("train", overrides=[*SMOKE, *overrides]))


@contextlib.contextmanager
def evaluator(trainer: Trainer):
    """A background evaluator for ``trainer``'s config, stopped at once afterwards whatever happened."""
    spec = trainer.action_spec.space
    bg = BackgroundEvaluator(trainer.cfg, trainer.run_dir, trainer.obs_size, spec.low, spec.high)
    try:
        yield bg
    finally:
        bg.close(kill=True)


class Killed(Exception):
    """Stands for SIGKILL right after a checkpoint."""


@pytest.mark.integration
def test_background_evaluator_scores_each_snapshot_as_the_training_process_does(tmp_path):
    """Three actor snapshots that drive the planner differently (output layer zeroed, its mean action at
    the low end, the middle and the high end of the weight ranges) and the baseline: the worker's metrics
    equal the training process's own evaluation of each snapshot, in the order they were sent. A snapshot
    is a copy: changing the actor after it was taken changes nothing."""
    trainer = Trainer(config("evaluation.max_agent_steps=30"), tmp_path)
    out = [m for m in actor_net(trainer.actor)[0] if isinstance(m, nn.Linear)][-1]
    tasks = [EvalTask(BASELINE, 0)]
    with torch.no_grad():
        out.weight.zero_()
        for loc in (-3.0, 0.0, 3.0):
            out.bias[:5] = loc
            tasks.append(trainer.snapshot(EVAL, for_best=True))
            trainer.frames += 64
        out.bias.fill_(9.0)  # after the snapshots: no evaluation may see this
    expected = [trainer.run_now(t) for t in tasks]
    assert len({m["eval/return"] for m in expected[1:]}) == 3  # the snapshots do differ
    with evaluator(trainer) as bg:
        for t in tasks:
            bg.submit(t)
        assert bg.pending == tasks
        done = bg.wait()
        assert [t for t, _ in done] == tasks and bg.pending == []
        assert [json.dumps(m) for _, m in done] == [json.dumps(m) for m in expected]
        assert bg.poll() == []
        # a task the worker cannot run: the trainer hears which one, and why
        bg.submit(EvalTask(EVAL, 999, {"no such weight": torch.zeros(1)}, True))
        with pytest.raises(BackgroundEvalError, match=r"(?s)eval at 999 frames failed.*no such weight"):
            bg.wait()


@pytest.mark.integration
def test_background_evaluator_that_dies_is_reported_with_its_task(tmp_path):
    trainer = Trainer(config(), tmp_path)
    with evaluator(trainer) as bg:
        bg.submit(trainer.snapshot(EVAL, for_best=True))
        bg._proc.kill()
        with pytest.raises(BackgroundEvalError, match=r"died \(exit code -9\) during eval at 0 frames"):
            bg.wait()


@pytest.mark.integration
@pytest.mark.parametrize(("frames", "evaluated"), [(128, [0, 64, 128]), (160, [0, 64, 128, 160])])
def test_training_with_background_evaluation_learns_and_scores_as_in_process(tmp_path, frames, evaluated):
    """The same run (deterministic single collector) with and without the background evaluator: the same
    trained networks, the same summary, the same evaluations at the same frames in the history, and the
    same best.pt (its frames and the snapshot's weights). The evaluations: at start, every 64 frames, and
    the final one, which is the periodic one when the run ends on a period (128 frames), never run twice."""
    runs = {}
    for background in (False, True):
        trainer = Trainer(config(f"evaluation.background={str(background).lower()}",
                                 f"collector.total_frames={frames}"), tmp_path / str(background))
        summary = trainer.run()
        best = load_checkpoint(tmp_path / str(background) / "checkpoints" / "best.pt")
        evals = [(h["frames"], json.dumps({k: v for k, v in h.items() if k.startswith("eval/")}))
                 for h in trainer.history if "eval/return" in h]
        runs[background] = (summary, [p.detach().clone() for p in trainer.algo.sac.parameters()], evals, best)
        assert trainer.background is None  # the worker is gone once the run ends
    (s0, p0, e0, b0), (s1, p1, e1, b1) = runs[False], runs[True]
    drop = ("wall_s", "segment_wall_s", "checkpoint", "logs")
    same = lambda s: json.dumps({k: v for k, v in s.items() if k not in drop}, sort_keys=True)  # noqa: E731 (NaN)
    assert same(s0) == same(s1)
    assert "baseline_sfw/return" in s1
    assert all(torch.equal(a, b) for a, b in zip(p0, p1, strict=True))
    assert e0 == e1 and [f for f, _ in e1] == evaluated
    assert b0["frames"] == b1["frames"] and b0["metrics"] == b1["metrics"]
    assert all(torch.equal(b0["actor"][k], b1["actor"][k]) for k in b0["actor"])


@pytest.mark.integration
def test_a_checkpoint_keeps_the_evaluations_in_flight_and_a_resumed_run_records_them(tmp_path):
    """Killed right after its first checkpoint, before any background result came back: the checkpoint
    lists the three evaluations in flight (baseline, untrained actor, the 64-frame snapshot, whose weights
    are the checkpoint's actor), and the resumed run records them first, in frame order, with the metrics
    of those snapshots, best.pt from the 64-frame one."""
    run = tmp_path / "run"
    trainer = Trainer(config("evaluation.background=true"), run)
    trainer.collect_background = lambda wait=False: {}  # nothing comes back before the kill
    save = trainer.save

    def save_then_die():
        save()
        raise Killed

    trainer.save = save_then_die
    with pytest.raises(Killed):
        trainer.run()
    assert trainer.background is None  # killed with the run
    state = load_checkpoint(run / "checkpoints")
    pending = [EvalTask.from_state(t) for t in state["pending_evaluations"]]
    assert [(t.prefix, t.frames, t.for_best) for t in pending] == [(BASELINE, 0, False), (EVAL, 0, False),
                                                                   (EVAL, 64, True)]
    assert pending[0].actor_state is None
    assert all(torch.equal(pending[2].actor_state[k], v) for k, v in state["actor"].items())
    assert not any("eval/return" in h for h in json.loads(state["history"]))

    resumed = Trainer(config(), run)  # in-process this time: the same evaluations, run at the start
    resumed.restore(run)
    key = lambda tasks: [(t.prefix, t.frames, t.for_best) for t in tasks]  # noqa: E731
    assert key(resumed.in_flight()) == key(pending)
    resumed.start_evaluations()
    assert resumed.in_flight() == []
    frames = [h["frames"] for h in resumed.history]
    assert frames == sorted(frames)
    got = {h["frames"]: h for h in resumed.history if "eval/return" in h}
    assert sorted(got) == [0, 64]
    for task in pending[1:]:
        want = resumed.run_now(task)
        assert json.dumps({k: got[task.frames][k] for k in want}) == json.dumps(want)
    assert json.dumps(resumed.baseline_metrics) == json.dumps(resumed.run_now(pending[0]))
    best = load_checkpoint(run / "checkpoints" / "best.pt")
    assert best["frames"] == 64 and all(torch.equal(best["actor"][k], v) for k, v in state["actor"].items())
