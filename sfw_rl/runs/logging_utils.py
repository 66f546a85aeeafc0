"""TorchRL loggers behind one small interface (CSV by default, TensorBoard optional), and the run's own
text log (what the run printed, kept in its folder)."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

from torchrl.record.loggers import get_logger

from sfw_rl.config import LoggerConfig


class RunLogger:
    """Scalars of a run under ``run_dir/logs``: one CSV file per metric (``logger=csv``), a TensorBoard event
    file (``logger=tensorboard``) or nothing (``logger=none``)."""

    def __init__(self, cfg: LoggerConfig, run_dir: Path):
        self.path = run_dir / "logs"
        try:
            self._logger = None if cfg.backend == "none" else get_logger(cfg.backend, logger_name=str(self.path),
                                                                           experiment_name="sfw_sac")
        except ImportError as err:  # a broken install: say which package, not TorchRL's import chain
            raise RuntimeError(f"logger={cfg.backend}: {err}; install the backend's package (`pip install "
                               f"{cfg.backend}`; sfw_rl's install brings tensorboard) or run with logger=csv") from None
        # TensorBoard's writer buffers events and flushes every 120 s, and nothing flushes it at exit: a short
        # run's file stayed empty and a long run lost its last two minutes, so each log call flushes it
        writer = getattr(self._logger, "experiment", None) if cfg.backend == "tensorboard" else None
        self._flush = writer.flush if writer is not None else None

    def forget_after(self, step: int) -> None:
        """A resumed run continues from its checkpoint's ``step``: what the run logged after it, before it was
        stopped, is dropped, so each step is logged once (CSV rows cut; TensorBoard told to purge the events
        after ``step``, as ``SummaryWriter(purge_step=...)`` does)."""
        if self._logger is None:
            return
        if self._flush is None:  # csv: one "step,value" file per metric
            for path in self.path.rglob("*.csv"):
                lines = path.read_text().splitlines(keepends=True)
                kept = [ln for ln in lines if not ln.strip() or _step_of(ln) <= step]
                if len(kept) != len(lines):
                    path.write_text("".join(kept))
            return
        from tensorboard.compat.proto.event_pb2 import Event, SessionLog

        writer = self._logger.experiment
        # TensorBoard drops the events at and after a restart's step: the checkpoint's own step is kept
        writer.file_writer.add_event(Event(step=step + 1, session_log=SessionLog(status=SessionLog.START)))
        writer.flush()

    def log(self, values: dict[str, float], step: int) -> None:
        if self._logger is None:
            return
        for k, v in values.items():
            self._logger.log_scalar(k, float(v), step=step)
        if self._flush is not None:
            self._flush()


def _step_of(line: str) -> float:
    try:
        return float(line.split(",", 1)[0])
    except ValueError:  # a header or a damaged row: kept
        return -float("inf")


def make_logger(cfg: LoggerConfig, run_dir: Path) -> RunLogger:
    return RunLogger(cfg, run_dir)


class _Tee:
    """A text stream that writes to ``terminal`` and to ``copy``; everything else is the terminal's (so
    ``isatty`` and ``fileno`` still describe the terminal, and progress bars behave as without it)."""

    def __init__(self, terminal: IO[str], copy: IO[str]):
        self._terminal, self._copy = terminal, copy

    def write(self, text: str) -> int:
        self._copy.write(text)
        return self._terminal.write(text)

    def flush(self) -> None:
        self._copy.flush()
        self._terminal.flush()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._terminal, name)


@contextlib.contextmanager
def echo_stdout_to(path: Path) -> Iterator[None]:
    """While open, what this process prints to stdout (status lines, ``tqdm.write``, the closing summary) is
    also appended to ``path``, so a run folder keeps what its run said, also when the jobs of a sweep share
    one terminal. The progress bar (stderr) and other processes' output are not copied."""
    terminal = sys.stdout
    with open(path, "a", buffering=1, encoding="utf-8") as copy:
        sys.stdout = _Tee(terminal, copy)  # type: ignore[assignment]
        try:
            yield
        finally:
            sys.stdout = terminal
