"""Checkpoints written atomically and loaded safely.

A checkpoint is written to a temporary file in the same folder and renamed into place, so a process
killed mid-write leaves the previous checkpoint intact. Loading uses ``torch.load(weights_only=True)``
(no arbitrary code from a file) and refuses a corrupt or mismatched file with one line naming it.
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import torch

LATEST = "latest.pt"
BEST = "best.pt"  # the actor of the best in-training evaluation (``best_metric``), beside latest.pt


class CheckpointError(RuntimeError):
    """A checkpoint is missing, corrupt or does not fit the model it is loaded into."""


def save_checkpoint(folder: Path, state: dict, config_yaml: str, frames: int, name: str = LATEST) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    payload = {"state": state, "config": config_yaml, "frames": frames, "format": 1}
    final = folder / name
    tmp = folder / f".{name}.tmp.{os.getpid()}"
    with open(tmp, "wb") as f:
        torch.save(payload, f)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, final)
    return final


def resolve_checkpoint(path: str | Path) -> Path:
    """What a user may name a checkpoint by -> what ``load_checkpoint`` reads: a training run folder ->
    its ``checkpoints/`` folder; a ``checkpoints/`` folder or a ``.pt`` file stays as it is."""
    p = Path(path)
    return p / "checkpoints" if p.is_dir() and (p / "checkpoints").is_dir() else p


def _load_failure(e: Exception) -> str:
    """Why ``torch.load`` refused a zip archive, in a few words (a file holding code raises a paragraph
    about ``weights_only``)."""
    if "weights_only" in str(e):
        return f"{type(e).__name__}: not a weights-only torch file"
    first = (str(e).splitlines() or [""])[0][:120]
    return f"{type(e).__name__}: {first}" if first else type(e).__name__


def load_checkpoint(path: Path) -> dict:
    """The ``state`` dict of a checkpoint file, or of ``<folder>/latest.pt`` for a folder, plus the payload's
    ``_config`` (YAML), ``_frames`` and the file's ``_path``."""
    path = Path(path)
    if path.is_dir():
        path = path / LATEST
    if not path.exists():
        raise CheckpointError(f"{path}: no checkpoint found")
    if not zipfile.is_zipfile(path):  # torch.save writes a zip archive; its end record is the last thing written
        what = "an empty file" if path.stat().st_size == 0 else "cut short, or not a torch file"
        raise CheckpointError(f"{path}: corrupt or unreadable checkpoint ({what})")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # torch raises many types for a damaged zip/pickle
        raise CheckpointError(f"{path}: corrupt or unreadable checkpoint ({_load_failure(e)})") from None
    if not isinstance(payload, dict) or payload.get("format") != 1 or "state" not in payload:
        raise CheckpointError(f"{path}: not an sfw_rl checkpoint (missing format/state)")
    return payload["state"] | {"_config": payload.get("config", ""), "_path": str(path),
                               "_frames": payload.get("frames")}
