"""Held-out evaluations in a process of their own, beside the training loop (``evaluation.background``).

Why: an evaluation in the training process stops the learner for its whole length (~17-25 s for the
64-episode validation set on these 2 cores, 16 times in a 300k-frame run), while at update-to-data ratio 1
the collector's core idles about 40% of the time, waiting for the learner. The background evaluator
scores a snapshot of the actor in that idle time and the learner never waits.

What stays the same: the evaluation itself (``runs.held_out.held_out``, the same code, scenarios and
seed), so a snapshot's metrics equal the in-process evaluation's (the thread count changes no metric:
tests/test_train.py), and training never reads them, so the learner's updates, the collected frames and
the final policy are those of an in-process run. What moves: when the metrics arrive (a few batches after
their snapshot; they are logged and kept in the history at the snapshot's frames), and ``best.pt``, which
the trainer writes from the snapshot that earned it when its metrics arrive.

Tasks go to the worker in order and come back in order, so ``best.pt`` sees the evaluations in the order an
in-process run does. A checkpoint keeps the tasks still in flight (``pending``); a resumed run submits
them again, so no evaluation is lost to a kill.
"""

from __future__ import annotations

import io
import multiprocessing as mp
import queue
import traceback
from dataclasses import dataclass
from pathlib import Path

import torch

from sfw_rl.config import TrainConfig
from sfw_rl.runs.workers import worker_context


@dataclass
class EvalTask:
    """One held-out evaluation: ``prefix`` (``eval`` or ``baseline_sfw``) at ``frames``, with the actor's
    weights at that moment (None for the baseline, whose weights are the config's); ``for_best``: whether
    it competes for ``best.pt`` (the periodic evaluations do; the untrained actor's at frame 0 does not)."""

    prefix: str
    frames: int
    actor_state: dict[str, torch.Tensor] | None = None
    for_best: bool = False

    def to_state(self) -> dict:
        return {"prefix": self.prefix, "frames": self.frames, "actor": self.actor_state, "for_best": self.for_best}

    @staticmethod
    def from_state(state: dict) -> EvalTask:
        return EvalTask(str(state["prefix"]), int(state["frames"]), state["actor"], bool(state["for_best"]))


def _pack(state: dict[str, torch.Tensor] | None) -> bytes | None:
    """Weights as bytes for the queue (no shared-memory handles left behind by a worker that dies)."""
    if state is None:
        return None
    buf = io.BytesIO()
    torch.save(state, buf)
    return buf.getvalue()


def _serve(cfg: TrainConfig, run_dir: str, obs_size: int, low: torch.Tensor, high: torch.Tensor,
           tasks: mp.Queue, results: mp.Queue) -> None:
    """The worker: builds the held-out envs and the actor once, then evaluates each task it is sent, in
    order, until it receives None. A failure is sent back as its traceback, then the worker ends."""
    try:
        from torchrl.data import Bounded

        from sfw_rl.agent.algorithms import make_policy_actor
        from sfw_rl.runs.held_out import actor_policy, baseline_policy, eval_parts, held_out

        torch.set_num_threads(max(1, cfg.evaluation.threads or cfg.learner_threads or cfg.threads))
        eval_sets = eval_parts(cfg)
        spec = Bounded(low=low.to(cfg.device), high=high.to(cfg.device), shape=low.shape, device=cfg.device)
        actor = make_policy_actor(cfg.agent, obs_size, spec).to(cfg.device).eval()
        while (task := tasks.get()) is not None:
            prefix, frames, packed = task
            if packed is None:
                policy = baseline_policy(cfg)
            else:
                actor.load_state_dict(torch.load(io.BytesIO(packed), map_location=cfg.device, weights_only=True))
                policy = actor_policy(actor)
            results.put(("ok", prefix, frames, held_out(cfg, eval_sets, policy, prefix, frames, Path(run_dir),
                                                         progress=False)))
    except Exception:  # noqa: BLE001 - sent to the trainer, which raises it with the task it failed on
        results.put(("error", None, None, traceback.format_exc()))


class BackgroundEvalError(RuntimeError):
    """The background evaluator failed or died; the message says at which evaluation and why."""


class BackgroundEvaluator:
    """A worker process that runs :class:`EvalTask` s in order (see the module's docstring).

    ``submit`` never blocks; ``poll`` returns the tasks finished so far with their metrics; ``wait``
    blocks until every submitted task has finished; ``pending`` lists those still in flight, oldest
    first. ``close`` stops the worker (at once with ``kill=True``)."""

    def __init__(self, cfg: TrainConfig, run_dir: Path, obs_size: int, low: torch.Tensor, high: torch.Tensor):
        ctx = worker_context()  # forked from the project's fork server (sfw_rl/runs/workers.py)
        self._tasks: mp.Queue = ctx.Queue()
        self._results: mp.Queue = ctx.Queue()
        self._proc = ctx.Process(target=_serve, name="sfw_rl-eval", daemon=True,
                                 args=(cfg, str(run_dir), obs_size, low.cpu(), high.cpu(), self._tasks,
                                       self._results))
        self._proc.start()
        self.pending: list[EvalTask] = []

    def submit(self, task: EvalTask) -> None:
        self.pending.append(task)
        self._tasks.put((task.prefix, task.frames, _pack(task.actor_state)))

    def _take(self, block: bool) -> list[tuple[EvalTask, dict[str, float]]]:
        done = []
        while self.pending:
            try:
                msg = self._results.get(timeout=1.0) if block else self._results.get_nowait()
            except queue.Empty:
                if self._proc.is_alive():
                    if block:
                        continue
                    break
                msg = self._last_words()
            status, prefix, frames, payload = msg
            task = self.pending[0]
            if status != "ok":
                raise BackgroundEvalError(f"background evaluation {task.prefix} at {task.frames} frames failed:\n"
                                          f"{payload}")
            if (prefix, frames) != (task.prefix, task.frames):
                raise BackgroundEvalError(f"background evaluator answered {prefix} at {frames} frames, expected "
                                          f"{task.prefix} at {task.frames}")
            done.append((self.pending.pop(0), payload))
        return done

    def _last_words(self) -> tuple:
        """A result the worker sent just before it ended, else the error of its death."""
        try:
            return self._results.get(timeout=1.0)
        except queue.Empty:
            task = self.pending[0]
            raise BackgroundEvalError(f"background evaluator died (exit code {self._proc.exitcode}) during "
                                      f"{task.prefix} at {task.frames} frames") from None

    def poll(self) -> list[tuple[EvalTask, dict[str, float]]]:
        return self._take(block=False)

    def wait(self) -> list[tuple[EvalTask, dict[str, float]]]:
        return self._take(block=True)

    def close(self, kill: bool = False) -> None:
        if self._proc.is_alive():
            if kill:
                self._proc.kill()
            else:
                self._tasks.put(None)
            self._proc.join(timeout=30)
            if self._proc.is_alive():
                self._proc.kill()
                self._proc.join()
        for q in (self._tasks, self._results):
            q.cancel_join_thread()  # whatever is still queued for a stopped worker must not hold up exit
            q.close()
