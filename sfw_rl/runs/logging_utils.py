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
    def __init__(self, cfg: LoggerConfig, run_dir: Path):
        self.path = run_dir / "logs"
        self._logger = None if cfg.backend == "none" else get_logger(cfg.backend, logger_name=str(self.path),
                                                                       experiment_name="sfw_sac")

    def log(self, values: dict[str, float], step: int) -> None:
        if self._logger is None:
            return
        for k, v in values.items():
            self._logger.log_scalar(k, float(v), step=step)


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
