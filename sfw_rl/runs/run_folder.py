"""What may happen to a run folder: no new run inside an old one, and no half-made folder left behind.

Hydra makes the run folder (and writes ``.hydra/`` into it) before an app starts, so both checks are
about folders Hydra has already touched: :func:`refuse_overwrite` is also run by a run-start callback
(:mod:`sfw_rl.runs.hydra_callbacks`) before Hydra writes, and :func:`discard_run_dir` removes what
Hydra made when the app then refuses its input.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from sfw_rl.runs.checkpoint import BEST, LATEST, CheckpointError, resolve_checkpoint


def refuse_overwrite(run_dir: Path, resume: str | None) -> None:
    """A new run must not write into a folder that already holds one (``hydra.run.dir`` set to an old run):
    its checkpoints and replay buffer would be replaced. Resuming that very run in place is allowed."""
    folder = run_dir / "checkpoints"
    held = [folder / n for n in (LATEST, BEST) if (folder / n).exists()]
    if not held:
        return
    if resume and resolve_checkpoint(resume).resolve() in (folder.resolve(), (folder / LATEST).resolve()):
        return
    raise CheckpointError(f"{run_dir}: already holds a run ({held[0].name}); continue it with resume={run_dir}, "
                          "or choose another hydra.run.dir")


REPORT_FILES = ("summary.json", "runs.csv", "table.md")  # what an evaluation writes into its folder


def refuse_report_overwrite(run_dir: Path) -> None:
    """An evaluation must not write into a folder that holds another evaluation's report or a training run
    (``hydra.run.dir`` set to an old folder): its runs.csv, summary.json and ``.hydra/`` config would be
    replaced, and the old folder's plots would stay beside the new numbers."""
    held = _held(run_dir)
    if held:
        what = "a training run" if held[0].name == "checkpoints" else "an evaluation"
        raise CheckpointError(f"{run_dir}: already holds {what} ({held[0].name}); choose another hydra.run.dir")


def _held(folder: Path) -> list[Path]:
    """What makes a folder an earlier run's or report's: a training run's checkpoints/ (first), a report's files."""
    return [p for p in (folder / "checkpoints", *(folder / n for n in REPORT_FILES)) if p.exists()]


_THERE_BEFORE: set[Path] = set()  # run folders that existed before this process's run started
APP_FOLDERS = ("logs", "checkpoints")  # what the training app makes in its folder before it has run


def note_run_folder(run_dir: Path) -> None:
    """Said by the run-start callbacks, before Hydra makes the folder: a folder that was there already (the
    user's own, or an old run's) is never removed by :func:`discard_run_dir`."""
    if run_dir.exists():
        _THERE_BEFORE.add(run_dir.resolve())


def discard_run_dir(run_dir: Path) -> None:
    """Remove a run folder this run made that holds nothing but Hydra's own files (``.hydra/`` and the app's
    empty or Hydra-made ``<app>.log``) and the app's own folders with no file in them (``logs/``,
    ``checkpoints/``), so bad input, a finished run resumed, or an export written elsewhere, leaves no half run
    behind. A folder that was there before the run (:func:`note_run_folder`) is never removed."""
    if not run_dir.is_dir() or Path.cwd().resolve().is_relative_to(run_dir.resolve()):
        return  # (never the folder the app runs in, or one above it)
    if run_dir.resolve() in _THERE_BEFORE:
        return

    def disposable(p: Path) -> bool:
        if p.name == ".hydra" or (p.is_file() and p.suffix == ".log"):
            return True
        return p.name in APP_FOLDERS and p.is_dir() and not any(q.is_file() for q in p.rglob("*"))

    if all(disposable(p) for p in run_dir.iterdir()):
        shutil.rmtree(run_dir, ignore_errors=True)


class SweepFolderTaken(Exception):
    """A multirun pointed at a sweep folder whose jobs already hold runs or reports."""


def refuse_sweep_overwrite(sweep_dir: Path) -> None:
    """A sweep must not run into the folder of an earlier sweep: Hydra would rewrite its jobs' ``.hydra/``
    and its ``multirun.yaml`` before any job could refuse (Hydra calls no run-start callback for a sweep)."""
    if not sweep_dir.is_dir():
        return
    taken = sorted(job for job in sweep_dir.iterdir() if job.is_dir() and _held(job))
    if taken:
        raise SweepFolderTaken(f"{sweep_dir}: holds an earlier sweep (e.g. {taken[0].name}/); choose another "
                               "hydra.sweep.dir (nothing was written)")
