"""Crashes and resume lose nothing; bad input is refused before any work, with one clear line."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from sfw_rl.record import read_episode
from sfw_rl.runs.checkpoint import CheckpointError, load_checkpoint, save_checkpoint

pytestmark = pytest.mark.integration  # subprocess runs of the apps: see pyproject markers

ROOT = Path(__file__).resolve().parents[1]
ENV = dict(os.environ, PYTHONPATH=str(ROOT), HYDRA_FULL_ERROR="0")
LONG = ["+experiment=smoke", "collector.total_frames=100000", "checkpoint_every_frames=32",
        "evaluation.every_frames=100000", "evaluation.baseline=false"]


def start(tmp_path: Path, *overrides: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "sfw_rl.train", *overrides], cwd=tmp_path, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_checkpoint(run: Path, frames: int, proc: subprocess.Popen, timeout: float = 240) -> dict:
    deadline = time.time() + timeout
    path = run / "checkpoints" / "latest.pt"
    while time.time() < deadline:
        if proc.poll() is not None:
            raise AssertionError(f"training ended early: {proc.stderr.read()[-2000:]}")
        if path.exists():
            try:
                state = load_checkpoint(path)
            except CheckpointError:
                state = None
            if state and state["frames"] >= frames:
                return state
        time.sleep(0.2)
    raise AssertionError(f"no checkpoint with {frames} frames after {timeout} s")


def test_sigkill_after_second_checkpoint_then_resume(tmp_path):
    run = tmp_path / "run"
    proc = start(tmp_path, *LONG, f"hydra.run.dir={run}")
    state = wait_for_checkpoint(run, 64, proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait(30)
    state = load_checkpoint(run / "checkpoints")  # the last complete checkpoint survived the kill
    frames, buffered = state["frames"], state["buffer_size"]
    assert frames >= 64 and buffered == frames
    total = frames + 64
    r = subprocess.run([sys.executable, "-m", "sfw_rl.train", "+experiment=smoke", f"collector.total_frames={total}",
                        "checkpoint_every_frames=32", f"resume={run}", f"hydra.run.dir={run}",
                        "evaluation.baseline=false"], cwd=tmp_path, env=ENV, capture_output=True, text=True,
                       timeout=600)  # the resumed run evaluates and checkpoints: minutes when the cores are shared
    assert r.returncode == 0, r.stderr[-3000:]
    assert f"resumed from {run / 'checkpoints' / 'latest.pt'}: {frames} frames, {buffered} transitions" in r.stdout
    final = load_checkpoint(run / "checkpoints")
    assert final["frames"] == total
    assert final["buffer_size"] == total  # the buffer continued from the checkpoint's transitions
    # the run's training time counts the killed segment up to its checkpoint, plus the resumed one
    summary = json.loads((run / "summary.json").read_text())
    assert state["wall_s"] > 0 and summary["segment_wall_s"] > 0
    assert summary["wall_s"] == pytest.approx(state["wall_s"] + summary["segment_wall_s"])


def test_sigint_writes_checkpoint_and_readable_mcap(tmp_path):
    run = tmp_path / "run"
    proc = start(tmp_path, "+experiment=smoke", "collector.total_frames=100000", "checkpoint_every_frames=32",
                 "evaluation.every_frames=32", "evaluation.max_agent_steps=6", "record.mcap=true",
                 "evaluation.baseline=false", f"hydra.run.dir={run}")
    wait_for_checkpoint(run, 32, proc)
    deadline = time.time() + 120
    while not list((run / "recordings").rglob("*.mcap")) and time.time() < deadline:
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGINT, err[-2000:]
    assert "SIGINT: stopped at" in err
    # the run folder's log keeps the stop and how to resume, though it went to stderr
    stop_line = next(line for line in err.splitlines() if line.startswith("SIGINT: stopped at"))
    assert stop_line in (run / "train.log").read_text().splitlines()
    state = load_checkpoint(run / "checkpoints")
    assert state["frames"] >= 32
    files = sorted((run / "recordings").rglob("*.mcap"))
    assert files
    for f in files:
        rec = read_episode(f)
        assert rec.steps > 0
        # the run's config as meta: its seed and settings directly under meta (not nested once more)
        meta = rec.record.meta
        assert meta["method"] == "eval" and meta["seed"] == 0
        assert meta["config"]["frames"] == int(f.parent.name.removeprefix("eval_"))  # recordings/eval_<frames>/
        assert meta["config"]["planner"]["v_max"] == pytest.approx(0.6)
    assert files[0].parent.name.startswith("eval_")  # recordings/<eval|baseline_sfw>_<frames>/ (docs/recording.md)


def test_corrupt_checkpoint_is_refused(tmp_path):
    folder = tmp_path / "checkpoints"
    save_checkpoint(folder, {"x": torch.ones(2)}, "a: 1", 10)
    data = (folder / "latest.pt").read_bytes()
    (folder / "latest.pt").write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match=r"latest.pt: corrupt or unreadable checkpoint"):
        load_checkpoint(folder)
    (folder / "latest.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="corrupt or unreadable"):
        load_checkpoint(folder)


def test_resume_from_corrupt_checkpoint_fails_cleanly(tmp_path):
    run = tmp_path / "old"
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "latest.pt").write_bytes(b"garbage")
    new = tmp_path / "new"
    r = subprocess.run([sys.executable, "-m", "sfw_rl.train", "+experiment=smoke", f"resume={run}",
                        f"hydra.run.dir={new}"], cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.strip().splitlines() if "error" in ln]
    assert lines and "latest.pt: corrupt or unreadable checkpoint" in lines[-1]
    assert not new.exists()


BAD = [
    ("reward.c_x=1", "c_x"),
    ("agent.lr=fast", "agent.lr"),
    ("weights.low=[0.1,0.1,2.0,0.5,0.5]", "weights.low[2] (velocity) = 2.0 is above weights.high[2]"),
    ("sim.dt=-0.1", "sim.dt: must be > 0"),
    ("env.agent_period=0.55", "env.agent_period = 0.55 s is not a whole multiple"),
    ("planner.rate_hz=7", "planner.rate_hz period"),
    ("best_metric=eval/sucess", "best_metric: 'eval/sucess' is not an evaluation key"),
    ("planner.inflation_radius=0.8", "planner.inflation_radius: inflation_radius / costmap_resolution must be <= 11"),
]


@pytest.mark.parametrize("override,message", BAD)
def test_bad_config_refused_before_any_work(tmp_path, override, message):
    out = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "sfw_rl.train", "+experiment=smoke", override, f"hydra.run.dir={out}"],
                       cwd=tmp_path, env=ENV, capture_output=True, text=True, timeout=120)
    assert r.returncode != 0
    assert message in r.stderr, r.stderr[-2000:]
    assert not out.exists(), "a refused run left an output folder behind"
