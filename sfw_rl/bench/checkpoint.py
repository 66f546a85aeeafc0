"""Seconds to checkpoint the replay buffer: the training's incremental memmap buffer against a whole dump."""

from __future__ import annotations

import os
import time

import torch


def bench_checkpoint(sizes=(100_000, 1_000_000), interval: int = 10_000, obs: int = 59) -> list[dict]:
    """Seconds to checkpoint the replay buffer at each fill (the ring full, so each checkpoint also writes its
    undo rows): ``memmap`` = the training's incremental buffer (``agent/replay.py``), ``dumps`` = a
    ``LazyTensorStorage`` buffer written whole with ``TensorDictReplayBuffer.dumps`` (before issue 16)."""
    import shutil
    import tempfile
    from pathlib import Path

    from tensordict import TensorDict
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    from sfw_rl.agent.replay import MemmapReplay

    rows = []
    for n in sizes:
        with tempfile.TemporaryDirectory(dir=os.environ.get("SFW_BENCH_TMP")) as tmp:
            buf = MemmapReplay(n, Path(tmp) / "memmap", undo_rows=interval + 256)
            chunk = 50_000
            for i in range(0, n, chunk):
                m = min(chunk, n - i)
                buf.extend({"observation": torch.randn(m, obs), "action": torch.rand(m, 5), "reward": torch.randn(m),
                            "next_observation": torch.randn(m, obs), "terminated": torch.zeros(m, dtype=torch.bool),
                            "discount": torch.full((m,), 0.99)})
            buf.save("warm")  # the fill's own dirty pages reach the disk first
            buf.extend({k: v[:interval] for k, v in buf.sample(interval).items()})  # one interval of new rows
            start = time.perf_counter()
            buf.save("1")
            memmap_s = time.perf_counter() - start
            td = TensorDict({"observation": buf.data["observation"].clone(), "action": buf.data["action"].clone(),
                             "next": {"observation": buf.data["next_observation"].clone(),
                                      "reward": buf.data["reward"].clone()[:, None]}}, batch_size=[n])
            del buf
            old = TensorDictReplayBuffer(storage=LazyTensorStorage(n))
            old.extend(td)
            start = time.perf_counter()
            old.dumps(Path(tmp) / "dumps")
            dumps_s = time.perf_counter() - start
            shutil.rmtree(Path(tmp) / "dumps", ignore_errors=True)
        rows.append({"bench": "checkpoint", "transitions": n, "interval": interval, "memmap_s": memmap_s,
                     "dumps_s": dumps_s})
        print(f"checkpoint at {n} transitions: memmap {memmap_s:.2f} s, dumps {dumps_s:.2f} s", flush=True)
    return rows
