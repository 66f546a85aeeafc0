"""Resume is exact: after a kill, the restored networks, target networks, optimisers, temperature, RNG,
exploration schedule and replay buffer equal the checkpoint's, and the learner continues exactly as the
run it was cut from would have; best.pt follows the evaluation.

What cannot be equal, and is not tested: the frames collected after a resume. The checkpoint holds the
learner, not the environments: episodes in flight when the run stopped (the simulator's state and its
generator, owned by ``SFWEnv``) restart from their seeded resets, so a resumed run collects different
transitions than the straight run would have, even with the deterministic ``collector=single``. Every
update after the resume is exact given its data (``test_learner_continues_exactly_after_a_kill``).
"""

import copy
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from sfw_rl.agent.replay import MemmapReplay
from sfw_rl.agent.sac import Learner
from sfw_rl.config import register
from sfw_rl.runs.checkpoint import CheckpointError, load_checkpoint
from sfw_rl.runs.policy_io import load_policy
from sfw_rl.train import Trainer

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONPATH=str(ROOT), HYDRA_FULL_ERROR="0")
SMOKE = ["+experiment=smoke", "collector.kind=single", "evaluation.baseline=false", "logger=none"]


def config(*overrides: str):
    register()
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        return OmegaConf.to_object(compose("train", overrides=[*SMOKE, *overrides]))


class Killed(Exception):
    """Stands for SIGKILL: the run stops between two statements, leaving only what is on disk."""


def schedule(frames: int, cfg) -> float:
    a = cfg.agent
    return 1.0 if frames < a.warmup_frames else a.random_prob * math.exp(-(frames - a.warmup_frames)
                                                                          / a.random_decay_frames)


def assert_tree_equal(a, b, path="") -> None:
    if isinstance(a, dict):
        assert set(a) == set(b), path
        for k in a:
            assert_tree_equal(a[k], b[k], f"{path}.{k}")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_tree_equal(x, y, f"{path}[{i}]")
    elif isinstance(a, torch.Tensor):
        assert torch.equal(a, b.to(a.device)), path
    else:
        assert a == b, path


@pytest.mark.integration
def test_learner_continues_exactly_after_a_kill(tmp_path):
    """A run checkpoints at 64 frames, collects 48 more (its 48-slot ring wraps over the checkpoint's
    transitions) and dies. The resumed trainer equals the trainer at the checkpoint in every part, and
    its next updates equal the ones the straight run would have made from that state."""
    cfg = config("collector.total_frames=160", "checkpoint_every_frames=64", "evaluation.every_frames=1000",
                 "agent.buffer_size=48", "agent.warmup_frames=32")
    run = tmp_path / "run"
    trainer = Trainer(cfg, run)
    save = trainer.save
    snap: dict = {}

    def save_then_snapshot():
        if trainer.frames >= 112:
            raise Killed
        path = save()
        if trainer.frames == 64:
            snap["state"] = copy.deepcopy(trainer.state())
            snap["buffer"] = {k: v.clone() for k, v in trainer.buffer.data.items()}
            snap["len_cursor"] = (len(trainer.buffer), trainer.buffer.cursor)
            # the straight run's learner from here: five updates on a copy, RNG put back afterwards
            rng = torch.get_rng_state()
            sac = copy.deepcopy(trainer.algo.sac)
            learner = Learner(sac, cfg.agent)
            learner.load_state_dict(copy.deepcopy(trainer.algo.learner.state_dict()))
            buf = MemmapReplay(cfg.agent.buffer_size, tmp_path / "straight_buffer", undo_rows=0)
            buf.restore(run / "checkpoints" / "buffer", load_checkpoint(path)["buffer"])
            snap["updates"] = torch.stack([learner.step(buf.sample(cfg.agent.batch_size)) for _ in range(5)])
            snap["params"] = [p.detach().clone() for p in sac.parameters()]
            torch.set_rng_state(rng)
        return path

    trainer.save = save_then_snapshot
    with pytest.raises(Killed):
        trainer.run()
    assert trainer.frames == 128 and snap["len_cursor"] == (48, 16)
    assert not torch.equal(trainer.buffer.data["observation"], snap["buffer"]["observation"])  # overwritten

    resumed = Trainer(cfg, run)
    resumed.restore(run)
    # every part of the state equals the checkpoint's
    state = resumed.state()
    for key in ("algorithm", "agent", "actor", "frames", "updates", "history", "best", "torch_rng"):
        assert_tree_equal(state[key], snap["state"][key], key)
    assert (len(resumed.buffer), resumed.buffer.cursor) == snap["len_cursor"]
    for k, v in snap["buffer"].items():
        assert torch.equal(resumed.buffer.data[k], v), k
    assert float(resumed.algo.policy.p) == pytest.approx(schedule(64, cfg))
    # and the learner continues exactly
    updates = torch.stack([resumed.update() for _ in range(5)])
    assert torch.equal(updates, snap["updates"])
    for p, q in zip(resumed.algo.sac.parameters(), snap["params"], strict=True):
        assert torch.equal(p.detach(), q)


def start(tmp_path: Path, *overrides: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "sfw_rl.train", *overrides], cwd=tmp_path, env=ENV,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


@pytest.mark.integration
def test_sigkill_then_restore_equals_the_checkpoint(tmp_path):
    """A real SIGKILL of the training process: the restored trainer (in another run folder, so the
    buffer's files are copied) holds exactly the networks, targets, optimisers, alpha, RNG, schedule
    and buffer size of the surviving checkpoint, and the killed run's buffer is left untouched."""
    run = tmp_path / "run"
    proc = start(tmp_path, *SMOKE, "collector.total_frames=100000", "checkpoint_every_frames=32",
                 "evaluation.every_frames=100000", f"hydra.run.dir={run}")
    deadline = time.time() + 240
    state = None
    while time.time() < deadline:
        assert proc.poll() is None, proc.stderr.read()[-2000:]
        try:
            state = load_checkpoint(run / "checkpoints")
        except CheckpointError:
            state = None
        if state and state["frames"] >= 96:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGKILL)
    proc.wait(30)
    state = load_checkpoint(run / "checkpoints")
    frames = state["frames"]
    assert frames >= 96
    source = {k: (run / "checkpoints" / "buffer" / f"{k}.bin").read_bytes() for k in ("observation", "reward")}

    cfg = config(f"resume={run}")
    trainer = Trainer(cfg, tmp_path / "resumed")
    trainer.restore(run)
    now = trainer.state()
    for key in ("algorithm", "agent", "actor", "torch_rng"):
        assert_tree_equal(now[key], state[key], key)
    assert (trainer.frames, trainer.updates) == (frames, state["updates"]) and state["updates"] > 0
    # the training time so far carries over (summary.json's wall_s adds the resumed segment to it)
    assert state["wall_s"] > 0 and now["wall_s"] == trainer.wall_s() == state["wall_s"]
    log_alpha = state["agent"]["sac"]["log_alpha"].item()
    assert trainer.algo.sac.log_alpha.item() == log_alpha != pytest.approx(math.log(0.2))
    # the target critic is restored, not re-copied from the critic
    assert not torch.equal(trainer.algo.sac.critic_target.weights[0], trainer.algo.sac.critic.weights[0])
    assert len(trainer.buffer) == state["buffer_size"] == frames
    assert float(trainer.algo.policy.p) == pytest.approx(schedule(frames, cfg))
    trainer.buffer.extend(trainer.buffer.sample(16))  # writing the copy leaves the killed run's files alone
    for k, data in source.items():
        assert (run / "checkpoints" / "buffer" / f"{k}.bin").read_bytes() == data


def test_restore_refuses_a_different_buffer_capacity(tmp_path):
    trainer = Trainer(config(), tmp_path / "a")
    trainer.buffer.extend({"observation": torch.zeros(8, trainer.obs_size), "reward": torch.ones(8)})
    trainer.save()
    other = Trainer(config("agent.buffer_size=1000"), tmp_path / "b")
    with pytest.raises(CheckpointError, match="capacity"):
        other.restore(tmp_path / "a")


def test_restore_refuses_a_truncated_buffer_file_with_its_path(tmp_path):
    trainer = Trainer(config(), tmp_path / "a")
    trainer.buffer.extend({"observation": torch.zeros(8, trainer.obs_size), "reward": torch.ones(8)})
    trainer.save()
    reward = tmp_path / "a" / "checkpoints" / "buffer" / "reward.bin"
    size = reward.stat().st_size
    with open(reward, "r+b") as f:
        f.truncate(size // 2)  # a partial copy
    with pytest.raises(CheckpointError, match=rf"reward.bin: replay buffer file is {size // 2} bytes, expected {size}"):
        Trainer(config(), tmp_path / "a").restore(tmp_path / "a")
    assert reward.stat().st_size == size // 2  # refused without zero-filling what was there


def test_best_checkpoint_by_success_then_return(tmp_path):
    trainer = Trainer(config(), tmp_path)
    best = tmp_path / "checkpoints" / "best.pt"
    seq = [((0.5, -10.0), True), ((0.5, -20.0), False), ((0.5, -5.0), True), ((0.4, 100.0), False),
           ((0.6, -100.0), True), ((0.6, -100.0), False)]
    for i, ((success, ret), better) in enumerate(seq):
        trainer.frames = 10 * (i + 1)
        with torch.no_grad():
            trainer.actor.module[0].module[0][0].bias.fill_(float(i))
        assert trainer.consider_best({"eval/success": success, "eval/return": ret}) is better, i
    assert load_checkpoint(best)["frames"] == 50
    actor = load_policy(best)
    assert torch.all(actor.module[0].module[0][0].bias == 4.0)  # the actor of the 5th evaluation
    assert trainer.best == [0.6, -100.0]
    trainer.save()
    again = Trainer(config(), tmp_path / "again")
    again.restore(tmp_path)
    assert again.best == [0.6, -100.0]  # a resumed run keeps comparing against the same best
    off = Trainer(config("best_metric="), tmp_path / "off")
    assert not off.consider_best({"eval/success": 1.0, "eval/return": 0.0})
    assert not (tmp_path / "off" / "checkpoints" / "best.pt").exists()


def test_a_resume_keeps_the_baseline_unless_what_it_depends_on_changed(tmp_path):
    """The static weights' evaluation is in the checkpoint: a resume with the same evaluation, reward,
    weights, env, planner and sim settings does not run it again (only execution settings may differ); one
    that changes any of them does."""
    cfg = config("evaluation.baseline=true")
    trainer = Trainer(cfg, tmp_path / "run")
    trainer.frames = 64  # past frame 0: no start evaluation of the actor either
    trainer.baseline_metrics = {"baseline_sfw/success": 0.5, "baseline_sfw/time_to_goal": float("nan")}
    trainer.save()

    def resumed(*overrides: str) -> tuple[Trainer, list[str]]:
        again = Trainer(config("evaluation.baseline=true", *overrides), tmp_path / "resumed")
        again.restore(tmp_path / "run")
        ran: list[str] = []
        again.run_now = lambda task: ran.append(task.prefix) or {}  # type: ignore[method-assign]
        again.record = lambda task, metrics, background: None  # type: ignore[method-assign]
        again.start_evaluations()
        return again, ran

    same, ran = resumed("planner.compile=false")  # an execution-only setting
    assert ran == [] and same.baseline_metrics["baseline_sfw/success"] == 0.5
    assert math.isnan(same.baseline_metrics["baseline_sfw/time_to_goal"])
    changed, ran = resumed("planner.v_max=0.5")
    assert ran == ["baseline_sfw"] and changed.baseline_metrics == {}
