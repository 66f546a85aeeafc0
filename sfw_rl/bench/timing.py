"""The two clocks every benchmark slice uses, so that a rate in one table and a time in another are
measured the same way.

- :func:`calls_per_second`: throughput of a call repeated for a while (``sim``);
- :func:`best_seconds`: the fastest of several calls (``planner``, ``record``): on a shared machine the
  minimum is the stable number, while a mean moves with whatever else runs on the cores.

``sync`` is called after every timed call (and inside the clock), so that CUDA work queued by the call is
counted; :func:`device_sync` gives the right one for a device. The learner slices (``sac``, ``train``,
``checkpoint``) time whole phases with ``time.perf_counter`` directly, because what they report (CPU-time
rates, warm-up seconds, one checkpoint write) is not a repeated call; their repeated pieces (the matmul
rate of ``sac``'s roofline, the learner's own update speed in ``train``) use the clocks here.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import torch


def _no_sync() -> None:
    pass


def device_sync(device: str) -> Callable[[], None]:
    """``torch.cuda.synchronize`` for a CUDA device (kernels run asynchronously), else a no-op."""
    return torch.cuda.synchronize if str(device).startswith("cuda") else _no_sync


def calls_per_second(fn: Callable[[], Any], min_time: float = 1.0, sync: Callable[[], None] = _no_sync) -> float:
    """Calls per second of ``fn``, after one warm-up call, over at least ``min_time`` seconds."""
    fn()
    sync()
    n, start = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        sync()
        elapsed = time.perf_counter() - start
        if elapsed >= min_time:
            return n / elapsed


def best_seconds(fn: Callable[[], Any], repeats: int = 3, min_time: float = 0.0, warmup: bool = True,
                 sync: Callable[[], None] = _no_sync) -> float:
    """Best wall time of one ``fn()`` call over at least ``repeats`` calls and ``min_time`` seconds of
    calls, after one untimed warm-up call unless ``warmup=False``."""
    if warmup:
        fn()
        sync()
    best, spent, n = math.inf, 0.0, 0
    while n < repeats or spent < min_time:
        t = time.perf_counter()
        fn()
        sync()
        dt = time.perf_counter() - t
        best, spent, n = min(best, dt), spent + dt, n + 1
    return best
