"""The run logger's backends: what a run logs can be read back after its process has exited."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from sfw_rl.config import LoggerConfig
from sfw_rl.runs.logging_utils import RunLogger

# a run's logging, in a process of its own that then exits without closing anything (as a run that ends or is
# stopped does): what is on disk afterwards is what a user gets
LOG_AND_EXIT = """
import sys
from pathlib import Path
from sfw_rl.config import LoggerConfig
from sfw_rl.runs.logging_utils import RunLogger
log = RunLogger(LoggerConfig(backend=sys.argv[1]), Path(sys.argv[2]))
log.log({"eval/success": 0.25, "train/reward": -1.5}, step=256)
log.log({"eval/success": 0.75, "train/reward": -0.5}, step=512)
"""


def log_in_subprocess(backend: str, run_dir: Path) -> None:
    subprocess.run([sys.executable, "-c", LOG_AND_EXIT, backend, str(run_dir)], check=True, capture_output=True,
                   timeout=300)


def test_csv_logger_keeps_every_value(tmp_path):
    log_in_subprocess("csv", tmp_path)
    scalars = tmp_path / "logs" / "sfw_sac" / "scalars"
    assert (scalars / "eval" / "success.csv").read_text().split() == ["256,0.25", "512,0.75"]
    assert (scalars / "train" / "reward.csv").read_text().split() == ["256,-1.5", "512,-0.5"]


def test_tensorboard_logger_flushes_before_the_process_exits(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    log_in_subprocess("tensorboard", tmp_path)
    events = EventAccumulator(str(tmp_path / "logs" / "sfw_sac"))
    events.Reload()
    assert sorted(events.Tags()["scalars"]) == ["eval/success", "train/reward"]
    assert [(e.step, e.value) for e in events.Scalars("eval/success")] == [(256, 0.25), (512, 0.75)]
    assert [(e.step, e.value) for e in events.Scalars("train/reward")] == [(256, -1.5), (512, -0.5)]


def test_no_logger_writes_nothing(tmp_path):
    RunLogger(LoggerConfig(backend="none"), tmp_path).log({"eval/success": 1.0}, step=1)
    assert not (tmp_path / "logs").exists()


def test_a_missing_backend_package_is_one_clear_line(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "torch.utils.tensorboard", None)  # as if tensorboard were not installed
    with pytest.raises(RuntimeError, match=r"^logger=tensorboard: .*`pip install tensorboard`.*logger=csv$"):
        RunLogger(LoggerConfig(backend="tensorboard"), tmp_path)
    assert not (tmp_path / "logs").exists()


def test_nothing_logged_leaves_no_file(tmp_path):
    """The backend is made at the first value: a run that logs nothing (a finished run resumed) leaves no
    event file or CSV folder that would keep its run folder from being removed."""
    for backend in ("csv", "tensorboard"):
        RunLogger(LoggerConfig(backend=backend), tmp_path).forget_after(10)
    assert not (tmp_path / "logs").exists() or not any(p.is_file() for p in (tmp_path / "logs").rglob("*"))


@pytest.mark.parametrize("backend", ["csv", "tensorboard"])
def test_a_resumed_run_logs_each_step_once(tmp_path, backend):
    """A run killed after its checkpoint at step 512 had logged 768 too; resumed from 512 it logs 768 again.
    Readers then see 256, 512 and the resumed run's 768 (CSV rows cut, TensorBoard's purge at 512)."""
    first = RunLogger(LoggerConfig(backend=backend), tmp_path)
    for step, value in ((256, 0.1), (512, 0.2), (768, 0.3)):
        first.log({"eval/success": value}, step=step)
    resumed = RunLogger(LoggerConfig(backend=backend), tmp_path)
    resumed.forget_after(512)
    resumed.log({"eval/success": 0.9}, step=768)
    if backend == "csv":
        rows = (tmp_path / "logs" / "sfw_sac" / "scalars" / "eval" / "success.csv").read_text().split()
        assert rows == ["256,0.1", "512,0.2", "768,0.9"]
        return
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(tmp_path / "logs" / "sfw_sac"))
    events.Reload()
    assert [(e.step, round(e.value, 6)) for e in events.Scalars("eval/success")] == [(256, 0.1), (512, 0.2),
                                                                                     (768, 0.9)]


def test_a_resume_drops_the_rows_of_the_evaluations_it_runs_again(tmp_path):
    """Background evaluations the checkpoint left pending (eval at 256) were logged by the killed run; the
    resumed run runs them again, so their rows go too, and only theirs (train/* at 256 stays)."""
    first = RunLogger(LoggerConfig(backend="csv"), tmp_path)
    first.log({"eval/success": 0.1, "train/reward": -1.0}, step=256)
    first.log({"eval/success": 0.2, "train/reward": -2.0}, step=512)
    RunLogger(LoggerConfig(backend="csv"), tmp_path).forget_after(512, [("eval", 256)])
    scalars = tmp_path / "logs" / "sfw_sac" / "scalars"
    assert (scalars / "eval" / "success.csv").read_text().split() == ["512,0.2"]
    assert (scalars / "train" / "reward.csv").read_text().split() == ["256,-1.0", "512,-2.0"]


def test_a_run_folder_log_keeps_what_went_to_stdout_and_the_warnings(tmp_path, capsys):
    """train.log: stdout is echoed while the run is open; warnings and a stop go to stderr and the log both,
    in the order they came; with no folder to write in, a warning still reaches stderr."""
    from sfw_rl.runs.logging_utils import echo_stdout_to, warn

    log = tmp_path / "train.log"
    warn("train: warning: before the run", log)
    with echo_stdout_to(log):
        print("checkpoint at 64 frames")
        warn("SIGINT: stopped at 64 frames; resume with resume=run", log)
    warn("no folder", tmp_path / "missing" / "train.log")
    out, err = capsys.readouterr()
    assert out == "checkpoint at 64 frames\n"
    assert err.splitlines() == ["train: warning: before the run",
                                "SIGINT: stopped at 64 frames; resume with resume=run", "no folder"]
    assert log.read_text().splitlines() == ["train: warning: before the run", "checkpoint at 64 frames",
                                            "SIGINT: stopped at 64 frames; resume with resume=run"]
