"""Hydra callbacks of ``python -m sfw_rl.train``.

Hydra writes ``.hydra/`` (config, overrides) into the run folder before the app starts, so the app's own
refusal of ``hydra.run.dir=<an old run>`` (:func:`sfw_rl.runs.run_folder.refuse_overwrite`) would come
after the old run's record of its config was replaced. This callback makes the same check first and,
where the app will refuse, tells Hydra not to write ``.hydra/`` at all: a refused run changes no file.
"""

from __future__ import annotations

import sys
from datetime import datetime
from pathlib import Path
from typing import Any

from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf, open_dict, read_write

from sfw_rl.runs.checkpoint import CheckpointError
from sfw_rl.runs.run_folder import (
    SweepFolderTaken,
    note_run_folder,
    refuse_overwrite,
    refuse_report_overwrite,
    refuse_sweep_overwrite,
)


def _refuse_taken_sweep(config: DictConfig) -> None:
    """``on_multirun_start`` of both apps: a sweep into an earlier sweep's folder stops here, in one line, before
    Hydra writes anything."""
    try:
        sweep_dir = Path(str(OmegaConf.select(config, "hydra.sweep.dir")))
    except Exception:
        return
    try:
        refuse_sweep_overwrite(sweep_dir)
    except SweepFolderTaken as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)


class KeepOldRunFolder(Callback):
    """``on_run_start``: no ``.hydra/`` written into a folder that holds another run; ``on_multirun_start``: no
    sweep into an earlier sweep's folder."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        _refuse_taken_sweep(config)

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        try:
            run_dir = Path(str(OmegaConf.select(config, "hydra.run.dir")))
            resume = OmegaConf.select(config, "resume")
        except Exception:  # an interpolation only the job can resolve: leave it to the app's own check
            return
        note_run_folder(run_dir)
        try:
            refuse_overwrite(run_dir, None if resume is None else str(resume))
        except (CheckpointError, OSError):  # the app refuses this run with one line; keep Hydra off the old one
            with read_write(config.hydra), open_dict(config.hydra):
                config.hydra.output_subdir = None
            return
        if resume is not None and (run_dir / ".hydra" / "config.yaml").exists():
            # a run resumed in place keeps its first .hydra/ (what sweep_summary and a reader of the folder take
            # for the run's config); each resume's own goes beside it, also when the resume is then refused
            with read_write(config.hydra), open_dict(config.hydra):
                config.hydra.output_subdir = f".hydra/resumed/{datetime.now():%Y-%m-%d_%H-%M-%S}"


class KeepOldReportFolder(Callback):
    """``on_run_start`` of ``python -m sfw_rl.evaluate``: no ``.hydra/`` written into a folder that already
    holds an evaluation's report or a training run (the app then refuses it with one line);
    ``on_multirun_start``: no sweep into an earlier sweep's folder."""

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        _refuse_taken_sweep(config)

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        try:
            run_dir = Path(str(OmegaConf.select(config, "hydra.run.dir")))
        except Exception:  # an interpolation only the job can resolve: leave it to the app's own check
            return
        note_run_folder(run_dir)
        try:
            refuse_report_overwrite(run_dir)
        except CheckpointError:
            with read_write(config.hydra), open_dict(config.hydra):
                config.hydra.output_subdir = None
