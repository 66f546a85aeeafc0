"""TorchRL loggers behind one small interface (CSV by default, TensorBoard optional)."""

from __future__ import annotations

from pathlib import Path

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
