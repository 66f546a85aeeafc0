"""nav2-style progress checker and recovery (sfw_rl.planner.recovery) and where it shows up."""

from __future__ import annotations

import pytest
import torch

from sfw_rl.envs.config import EnvConfig
from sfw_rl.envs.rollout import constant_weights, run_episodes
from sfw_rl.envs.sfw_env import EnvParts, SFWEnv
from sfw_rl.planner import PlannerConfig
from sfw_rl.planner.recovery import FAILED, NONE, RECOVERY, RETRY, Recovery
from sfw_rl.record.from_batch import episode_records
from sfw_rl.results.metrics import episode_metrics
from sfw_rl.sim.world import parse_world
from tests.conftest import room_world


def _run(cfg: PlannerConfig, moving: bool, seconds: float = 120.0, dt: float = 0.1):
    """Drive the state machine of one row that stands still (or moves 0.1 m/s); events by time."""
    rec = Recovery(cfg, 1, "cpu")
    xy = torch.zeros(1, 2)
    rec.reset(torch.ones(1, dtype=torch.bool), xy, torch.zeros(1))
    events, holds = [], []
    for k in range(int(seconds / dt) + 1):
        t = torch.tensor([k * dt])
        hold, ev = rec.update(xy, t, torch.ones(1, dtype=torch.bool))
        if int(ev[0]) != NONE:
            events.append((round(k * dt, 1), int(ev[0])))
        holds.append(bool(hold[0]))
        if moving and not hold[0]:
            xy = xy + torch.tensor([[0.1 * dt, 0.0]])
    return events, holds


def test_progress_checker_and_recovery_timeline():
    """No progress for 10 s -> recovery (stop 5 s) -> retry; six times, then the navigation fails."""
    events, holds = _run(PlannerConfig(), moving=False)
    starts = [t for t, e in events if e == RECOVERY]
    retries = [t for t, e in events if e == RETRY]
    assert starts == [10.0, 25.0, 40.0, 55.0, 70.0, 85.0]
    assert retries == [15.0, 30.0, 45.0, 60.0, 75.0, 90.0]
    assert [t for t, e in events if e == FAILED] == [100.0]
    assert all(holds[int(t * 10)] for t in (10.0, 12.0, 14.9)) and not holds[151]
    assert all(holds[1001:])  # stopped for good


def test_progress_resets_the_checker_and_it_can_be_switched_off():
    """0.1 m/s covers 0.5 m in 5 s < 10 s: never a recovery. recovery: false: never an event."""
    assert _run(PlannerConfig(), moving=True)[0] == []
    events, holds = _run(PlannerConfig(recovery=False), moving=False)
    assert events == [] and not any(holds)
    events, _ = _run(PlannerConfig(progress_time=4.0, recovery_wait=1.0, max_recoveries=1), moving=False)
    assert events == [(4.0, RECOVERY), (5.0, RETRY), (9.0, FAILED)]


@pytest.mark.integration
def test_recoveries_in_trace_metrics_and_events():
    """A robot whose goal lies behind a wall of standing people it cannot pass: the env's trace carries
    the recovery events, the metrics count them and the episode record lists them."""
    people = [{"start": [5.0, y], "behaviour": "static"} for y in (0.5, 1.3, 2.1, 2.9, 3.7, 4.5, 5.3, 6.1, 6.9,
                                                                  7.7, 8.5, 9.3)]
    world = parse_world(room_world(scenarios={"blocked": {
        "robot": {"start": [2.0, 5.0, 0.0], "goal": [8.0, 5.0]}, "time_limit": 40, "pedestrians": people}}))
    parts = EnvParts(world=world, env=EnvConfig(batch_size=2),
                     planner=PlannerConfig(progress_time=5.0, recovery_wait=2.0, laser_stride=10))
    env = SFWEnv(parts, clamp_actions=False, trace=True)
    batch = run_episodes(env, constant_weights(torch.tensor([1.0, 0.6, 0.8, 2.0, 2.0])), torch.zeros(2).long())
    assert not batch.success.any()
    codes = batch.trace.recovery_event
    assert ((codes == RECOVERY).sum(0) >= 3).all() and ((codes == RETRY).sum(0) >= 2).all()
    m = episode_metrics(batch)
    assert torch.equal(m["recoveries"], (codes == RECOVERY).sum(0).to(m["recoveries"].dtype))
    names = [name for _, name in episode_records(batch)[0].events]
    assert any(n.startswith("progress check failed: recovery 1") for n in names)
    assert any("global path re-planned" in n for n in names)
