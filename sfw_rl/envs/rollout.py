"""Run one episode per env row to its end, for evaluation: any weight policy, fixed scenario per row."""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import torch
from tensordict import TensorDictBase
from torchrl.envs.utils import step_mdp
from tqdm import tqdm

from .sfw_env import SFWEnv
from .trace import BatchScene, EpisodeTrace

WeightPolicy = Callable[[TensorDictBase], torch.Tensor]


@dataclass
class EpisodeBatch:
    """Outcome of one episode per row, the scene they ran in and, if the env traced, every planner cycle
    (:class:`~sfw_rl.envs.trace.EpisodeTrace`, ``[T, B, ...]``)."""

    scenario: torch.Tensor  # [B] index into scene.scenario_names
    success: torch.Tensor  # [B] bool
    collision: torch.Tensor
    timeout: torch.Tensor
    episode_return: torch.Tensor
    time: torch.Tensor  # sim seconds until the episode ended
    goal: torch.Tensor  # [B,2]
    time_limit: torch.Tensor
    paths: list  # [B] global paths (numpy [N,2]) as planned at the reset
    people_radius: torch.Tensor  # [B,P]
    scene: BatchScene
    trace: EpisodeTrace | None = None

    def select(self, rows: torch.Tensor) -> EpisodeBatch:
        """The episodes of ``rows`` [N] (indices), in that order."""
        r = rows.to(self.success.device)
        return replace(self, scenario=self.scenario[rows.to(self.scenario.device)], success=self.success[r],
                       collision=self.collision[r], timeout=self.timeout[r], episode_return=self.episode_return[r],
                       time=self.time[r], goal=self.goal[r], time_limit=self.time_limit[r],
                       paths=[self.paths[i] for i in rows.tolist()], people_radius=self.people_radius[r],
                       trace=None if self.trace is None else self.trace.select(rows))

    @property
    def valid(self) -> torch.Tensor:
        """[T,B]: snapshots up to and including the first one taken after the episode ended."""
        if self.trace is None:
            raise ValueError("EpisodeBatch.valid: the batch has no trace (build the env with trace=True)")
        return self.trace.valid

    @property
    def names(self) -> list[str]:
        """The scenario name of every row."""
        return [self.scene.scenario_names[int(i)] for i in self.scenario.tolist()]


class EpisodeProgress:
    """Finished episodes of an evaluation on stderr: a tqdm bar on a terminal; in a log file one plain line
    (done of total, elapsed, ETA) every ``every_s`` seconds and at the end, never bar redraws. ``label``
    None: silent. ``bar``: force the bar (True) or the lines (False); None decides by the terminal.

    Every row of a batch runs at once, so episodes finish in a burst near the end and a rate of finished
    episodes says nothing early on: with ``steps`` (the agent steps of the longest episode) the ETA is
    the bound from the steps done so far (``ETA <= ...``; the batch stops sooner once every row is done)."""

    def __init__(self, label: str | None, total: int, every_s: float = 30.0, bar: bool | None = None,
                 steps: int | None = None):
        self.label, self.total, self.every_s, self.steps = label, total, every_s, steps
        self.step = 0
        self.done, self.start = 0, time.perf_counter()
        self.last = self.start
        tty = sys.stderr.isatty() if bar is None else bool(bar)
        self.bar = tqdm(total=total, desc=label, unit="episode", dynamic_ncols=True, leave=False) \
            if label is not None and tty else None
        self.lines = label is not None and not tty

    def update(self, n: int, step: int | None = None) -> None:
        """``n`` more episodes finished; ``step``: agent steps done so far."""
        self.done += n
        if step is not None:
            self.step = step
        if self.bar is not None:
            self.bar.update(n)
        elif self.lines and time.perf_counter() - self.last >= self.every_s:
            self._line()

    def _line(self) -> None:
        self.last = now = time.perf_counter()
        elapsed = now - self.start
        if self.done >= self.total:
            eta = "0 s"
        elif self.steps and self.step:
            eta = f"<= {elapsed / self.step * (self.steps - self.step):.0f} s (step {self.step}/{self.steps})"
        elif self.done:
            eta = f"{elapsed / self.done * (self.total - self.done):.0f} s"
        else:
            eta = "?"
        print(f"{self.label}: {self.done}/{self.total} episodes, elapsed {elapsed:.0f} s, ETA {eta}",
              file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.lines:
            self._line()


def constant_weights(weights: torch.Tensor) -> WeightPolicy:
    """A policy that always answers the same weights [5] (the static SFW and DWA baselines)."""

    def policy(td: TensorDictBase) -> torch.Tensor:
        return weights.to(td.device).expand(*td.batch_size, weights.shape[-1])

    return policy


def evaluate_episodes(env: SFWEnv, policy: WeightPolicy, scenario: torch.Tensor, max_agent_steps: int | None = None,
                      draw: torch.Tensor | None = None, progress: str | None = None,
                      progress_bar: bool | None = None) -> tuple[EpisodeBatch, dict[str, torch.Tensor]]:
    """The one evaluation path of ``train`` (periodic and final) and ``evaluate``: :func:`run_episodes` on a
    traced env, then every metric of :data:`sfw_rl.results.metrics.METRIC_KEYS` per row [B]."""
    from sfw_rl.results.metrics import episode_metrics

    if not env.trace_enabled:
        raise ValueError("evaluate_episodes: the env must trace (SFWEnv(..., trace=True)) for the metrics")
    batch = run_episodes(env, policy, scenario, max_agent_steps, draw, progress, progress_bar)
    return batch, episode_metrics(batch)


def run_episodes(env: SFWEnv, policy: WeightPolicy, scenario: torch.Tensor, max_agent_steps: int | None = None,
                 draw: torch.Tensor | None = None, progress: str | None = None,
                 progress_bar: bool | None = None) -> EpisodeBatch:
    """Reset every row to ``scenario`` [B] and step until all rows are done (no auto-reset). Rows with the same
    ``draw`` id [B] start from the same randomisation draw (paired comparisons: id = scenario x run).
    ``progress``: a label for the progress of finished episodes (None: silent); ``progress_bar``: a bar
    (True), plain lines (False) or decided by the terminal (None), see :class:`EpisodeProgress`."""
    env.fixed_scenarios = scenario.to(env.device)
    env.fixed_draws = None if draw is None else draw.to(env.device)
    try:
        td = env.reset()
    finally:
        env.fixed_scenarios = None
        env.fixed_draws = None
    b = env.batch_size[0]
    st = env.sim.state
    goal, time_limit = st.goal.clone(), st.time_limit.clone()
    paths = env.sim.global_paths()
    limit = max_agent_steps or int(time_limit.max().item() / env.parts.env.agent_period) + 2
    finished = torch.zeros(b, dtype=torch.bool, device=env.device)
    out = {k: torch.zeros(b, device=env.device) for k in ("success", "collision", "timeout", "return", "time")}
    bar = EpisodeProgress(progress, b, bar=progress_bar, steps=limit)
    for k_step in range(limit):
        td.set("action", policy(td))
        td = env.step(td)
        nxt = td.get("next")
        reward = nxt.get("reward").squeeze(-1)
        out["return"] = torch.where(finished, out["return"], out["return"] + reward)
        done = nxt.get("done").squeeze(-1)
        newly = done & ~finished
        info = nxt.get("info")
        for k in ("success", "collision", "timeout"):
            out[k] = torch.where(newly, info.get(k).squeeze(-1), out[k])
        out["time"] = torch.where(newly, info.get("episode_time").squeeze(-1), out["time"])
        finished |= done
        bar.update(int(newly.sum()), k_step + 1)
        if bool(finished.all()):
            break
        td = step_mdp(td)
    bar.close()
    if env.trace_enabled and env.snapshots:
        env._record_final()
    trace = EpisodeTrace.stack(env.snapshots) if env.snapshots else None
    return EpisodeBatch(scenario=scenario.clone(), success=out["success"].bool(), collision=out["collision"].bool(),
                        timeout=out["timeout"].bool(), episode_return=out["return"], time=out["time"], goal=goal,
                        time_limit=time_limit, paths=paths, people_radius=st.ped_radius.clone(),
                        scene=BatchScene.of(env), trace=trace)
