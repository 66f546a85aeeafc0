"""How this project starts its worker processes (collector and ``ParallelEnv`` workers, the background
evaluator): forked from a fork server that has imported the project once.

A ``spawn``ed worker is a fresh interpreter that imports torch, TorchRL and this package (~4-5 s of one
core) before it reads its arguments, and multiprocessing writes those arguments (~170 KB: the env's parts)
into a 64 KB pipe, so the parent waits for each worker's imports in turn: two collector workers held a
training's start-up for ~9-10 s while the other core idled. A fork server does those imports once, in a
process started at the beginning of a run (beside the baseline evaluation), and forks every worker from it
in ~0.2 s.

Not plain ``fork``: by the time workers start, the training process has compiled (``torch.compile``
even sets the global start method to ``fork`` the first time it compiles) and run threads; a worker forked
from it inherits inductor's compile pool without its threads and hangs on its first compilation. The
server never ran anything. Where a platform has no fork server (Windows), workers are spawned.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from multiprocessing.context import BaseContext

# what the server imports before it forks anything: the training app (everything a worker unpickles), with
# runpy's warning about re-running an app module in each worker silenced (see the module's docstring)
PRELOAD = ["sfw_rl.runs.fork_server_preload"]

START_METHOD = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"


def use_worker_start_method() -> str:
    """Make the fork server (else ``spawn``) the global start method, which TorchRL's collectors and
    ``ParallelEnv`` follow; again after ``torch.compile`` has changed it. Returns the method."""
    if mp.get_start_method(allow_none=True) != START_METHOD:
        if START_METHOD == "forkserver":
            mp.set_forkserver_preload(PRELOAD)  # takes effect when the server starts (once per process)
        mp.set_start_method(START_METHOD, force=True)
    return START_METHOD


def start_worker_server() -> None:
    """Start the fork server now, so its imports run while this process does other work and the first
    worker need not wait for them. Idempotent; a no-op where workers are spawned."""
    if use_worker_start_method() == "forkserver":
        from multiprocessing import forkserver

        forkserver.ensure_running()


def worker_context() -> BaseContext:
    """The multiprocessing context for a worker this project starts itself."""
    return mp.get_context(use_worker_start_method())


def available_cores() -> int:
    """Cores this process may run on (its affinity where the platform tells it)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
