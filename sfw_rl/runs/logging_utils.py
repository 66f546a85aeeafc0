"""TorchRL loggers behind one small interface (CSV by default, TensorBoard optional), and the run's own
text log (what the run printed, kept in its folder)."""

from __future__ import annotations

import contextlib
import math
import sys
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO, Any

from torchrl.record.loggers import get_logger

from sfw_rl.config import LoggerConfig


class RunLogger:
    """Scalars of a run under ``run_dir/logs``: one CSV file per metric (``logger=csv``), a TensorBoard event
    file (``logger=tensorboard``) or nothing (``logger=none``). The backend is made at the first value, so a
    run that logs nothing (a finished run resumed, a refused one) leaves no file behind."""

    def __init__(self, cfg: LoggerConfig, run_dir: Path):
        self.path = run_dir / "logs"
        self.backend = cfg.backend
        self._logger: Any = None
        if cfg.backend == "tensorboard":  # a broken install is said now, not at the first value
            try:
                import torch.utils.tensorboard  # noqa: F401
            except ImportError as err:  # say which package, not TorchRL's import chain
                raise RuntimeError(f"logger={cfg.backend}: {err}; install the backend's package (`pip install "
                                   f"{cfg.backend}`; sfw_rl's install brings tensorboard) or run with logger=csv"
                                   ) from None

    def _backend(self) -> Any:
        if self._logger is None and self.backend != "none":
            self._logger = get_logger(self.backend, logger_name=str(self.path), experiment_name="sfw_sac")
        return self._logger

    def forget_after(self, step: int, redo: Iterable[tuple[str, int]] = ()) -> None:
        """A resumed run continues from its checkpoint's ``step``: what the run logged after it, before it was
        stopped, is dropped, so each step is logged once. ``redo``: (prefix, step) of the evaluations the
        checkpoint left unfinished, which the killed run may have logged already and the resumed one runs again.
        CSV: those rows are cut. TensorBoard: told to purge the events after ``step``, as
        ``SummaryWriter(purge_step=...)`` does; TensorBoard's fast loader (``--load_fast``, its default where
        tensorboard-data-server is installed) ignores that, and ``redo`` steps cannot be purged there."""
        if self.backend == "none":
            return
        if self.backend == "csv":  # one "step,value" file per metric, scalars/<prefix>/<name>.csv
            again = set(redo)
            for path in self.path.rglob("*.csv"):
                prefix = path.parent.name
                lines = path.read_text().splitlines(keepends=True)

                def keep(line: str, prefix: str = prefix) -> bool:
                    at = _step_of(line)
                    return not line.strip() or at == -math.inf or (at <= step and (prefix, int(at)) not in again)

                kept = [ln for ln in lines if keep(ln)]
                if len(kept) != len(lines):
                    path.write_text("".join(kept))
            return
        if not any(self.path.rglob("events.out.tfevents.*")):  # nothing logged before: nothing to purge
            return
        from tensorboard.compat.proto.event_pb2 import Event, SessionLog

        writer = self._backend().experiment
        # TensorBoard drops the events at and after a restart's step: the checkpoint's own step is kept
        writer.file_writer.add_event(Event(step=step + 1, session_log=SessionLog(status=SessionLog.START)))
        writer.flush()

    def log(self, values: dict[str, float], step: int) -> None:
        logger = self._backend()
        if logger is None:
            return
        for k, v in values.items():
            logger.log_scalar(k, float(v), step=step)
        if self.backend == "tensorboard":
            # TensorBoard's writer buffers events and flushes every 120 s, and nothing flushes it at exit: a
            # short run's file stayed empty and a long run lost its last two minutes
            logger.experiment.flush()


def _step_of(line: str) -> float:
    try:
        return float(line.split(",", 1)[0])
    except ValueError:  # a header or a damaged row: kept
        return -math.inf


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


def warn(line: str, log: Path | None = None) -> None:
    """``line`` to stderr, where warnings and stops belong, and appended to the run's log ``log`` as well:
    :func:`echo_stdout_to` copies stdout only (the progress bar draws on stderr), so without this the run
    folder would lose the warnings and the "stopped ... resume with" line a reader looks for first. A log
    that cannot be written (no run folder yet) is skipped."""
    print(line, file=sys.stderr)
    if log is not None:
        try:
            with open(log, "a", encoding="utf-8") as f:
                f.write(line + "\n")
        except OSError:
            pass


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
