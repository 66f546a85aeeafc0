"""Replay buffer in memory-mapped files, persisted incrementally, sampled without TensorDict overhead.

The ring of transitions lives in one file per field under ``checkpoints/buffer/`` (``torch.from_file``
with ``shared=True``: writes go straight to the page cache and survive a killed process), so a
checkpoint does not rewrite the buffer: it syncs the files' dirty pages and records ``len`` and the
write cursor. A checkpoint must also survive what the run writes after it: once the ring wraps, new
transitions overwrite slots the checkpoint counts as its own, so each checkpoint saves an *undo* copy
of the next ``undo_rows`` slots it owns (at most one checkpoint interval plus a batch: constant in the
buffer size). Resuming copies those rows back, so the buffer equals the checkpoint's exactly.

Fields are the learner's flat tensors (:data:`sfw_rl.agent.sac.BATCH_KEYS`); sampling is uniform with
replacement from torch's global generator (``torch.randint``), like TorchRL's ``RandomSampler``.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import torch

META = "meta.json"


class ReplayBufferError(RuntimeError):
    """The replay buffer files of a checkpoint are missing, truncated or of another size."""


class MemmapReplay:
    def __init__(self, capacity: int, folder: Path, undo_rows: int):
        self.capacity = int(capacity)
        self.folder = Path(folder)
        self.undo_rows = max(0, min(int(undo_rows), self.capacity))
        self.data: dict[str, torch.Tensor] = {}
        self.len = 0
        self.cursor = 0

    def __len__(self) -> int:
        return self.len

    # ------------------------------------------------------------------ storage

    def _path(self, key: str) -> Path:
        return self.folder / f"{key}.bin"

    def _allocate(self, spec: dict[str, tuple[list[int], str]], fresh: bool) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        for key, (shape, dtype_name) in spec.items():
            dtype = getattr(torch, dtype_name)
            numel = self.capacity * int(torch.Size(shape).numel())
            nbytes = numel * torch.empty((), dtype=dtype).element_size()
            path = self._path(key)
            if fresh or not path.exists() or path.stat().st_size != nbytes:
                with open(path, "wb") as f:
                    f.truncate(nbytes)  # sparse: the disk fills as the ring does
            self.data[key] = torch.from_file(str(path), shared=True, size=numel, dtype=dtype).view(
                self.capacity, *shape)
        (self.folder / META).write_text(json.dumps({"capacity": self.capacity, "spec": spec}))

    def spec(self) -> dict[str, tuple[list[int], str]]:
        return {k: (list(v.shape[1:]), str(v.dtype).removeprefix("torch.")) for k, v in self.data.items()}

    def extend(self, batch: dict[str, torch.Tensor]) -> None:
        n = next(iter(batch.values())).shape[0]
        if not self.data:
            self._allocate({k: (list(v.shape[1:]), str(v.dtype).removeprefix("torch.")) for k, v in batch.items()},
                           fresh=True)
        idx = (self.cursor + torch.arange(n)) % self.capacity
        for k, v in self.data.items():
            v[idx] = batch[k].to(v.dtype)
        self.cursor = (self.cursor + n) % self.capacity
        self.len = min(self.len + n, self.capacity)

    def sample(self, batch_size: int, device: str | torch.device = "cpu") -> dict[str, torch.Tensor]:
        idx = torch.randint(self.len, (batch_size,))
        return {k: v.index_select(0, idx).to(device, non_blocking=True) for k, v in self.data.items()}

    # ------------------------------------------------------------------ persistence

    def save(self, tag: str) -> dict:
        """Sync the files, write the undo rows of this checkpoint (``undo_<tag>.pt``) and return the
        metadata the checkpoint keeps. Call :meth:`drop_old_undo` once the checkpoint is in place."""
        for k in self.data:
            fd = os.open(self._path(k), os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        undo = None
        if self.data and self.undo_rows:
            idx = (self.cursor + torch.arange(self.undo_rows)) % self.capacity
            idx = idx[idx < self.len]  # slots holding this checkpoint's transitions that the run will overwrite
            if idx.numel():
                undo = f"undo_{tag}.pt"
                tmp = self.folder / f".{undo}.tmp.{os.getpid()}"
                with open(tmp, "wb") as f:
                    torch.save({"index": idx, "rows": {k: v[idx].clone() for k, v in self.data.items()}}, f)
                    f.flush()
                    os.fsync(f.fileno())
                os.replace(tmp, self.folder / undo)
        return {"len": self.len, "cursor": self.cursor, "capacity": self.capacity, "undo": undo,
                "spec": json.dumps(self.spec())}

    def drop_old_undo(self, keep: str | None) -> None:
        for p in self.folder.glob("undo_*.pt"):
            if p.name != keep:
                p.unlink(missing_ok=True)

    def restore(self, source: Path, meta: dict) -> None:
        """Open (or, from another run's folder, copy) the files of ``source`` and roll them back to
        the checkpoint ``meta`` describes."""
        source = Path(source)
        if int(meta["capacity"]) != self.capacity:
            raise ReplayBufferError(f"{source}: replay buffer capacity {meta['capacity']} in the checkpoint, "
                                    f"{self.capacity} here (agent.buffer_size)")
        spec = {k: (list(s), d) for k, (s, d) in json.loads(meta["spec"]).items()}
        if not spec:
            return
        if source.resolve() != self.folder.resolve():
            self.folder.mkdir(parents=True, exist_ok=True)
            for k in spec:
                shutil.copyfile(source / f"{k}.bin", self._path(k))
            if meta.get("undo"):
                shutil.copyfile(source / meta["undo"], self.folder / meta["undo"])
        for k, (shape, dtype_name) in spec.items():
            path = self._path(k)
            if not path.exists():
                raise ReplayBufferError(f"{path}: replay buffer file missing")
            expected = self.capacity * torch.Size(shape).numel() * getattr(torch, dtype_name).itemsize
            if path.stat().st_size != expected:  # a partial copy: never zero-fill it and train on nothing
                raise ReplayBufferError(f"{path}: replay buffer file is {path.stat().st_size} bytes, expected "
                                        f"{expected} (agent.buffer_size x field size)")
        if meta.get("undo") and not (self.folder / meta["undo"]).exists():
            raise ReplayBufferError(f"{self.folder / meta['undo']}: undo rows of the checkpoint missing")
        self._allocate(spec, fresh=False)
        if meta.get("undo"):
            undo = torch.load(self.folder / meta["undo"], weights_only=True)
            for k, v in self.data.items():
                v[undo["index"]] = undo["rows"][k]
        self.len, self.cursor = int(meta["len"]), int(meta["cursor"])
