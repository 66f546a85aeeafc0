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


def test_give_way_pulls_over_to_the_right_then_waits():
    """give_way: the recovery first turns right by give_way_turn, drives until the scan shows
    give_way_clearance to the right, turns back, and only then waits recovery_wait before the retry."""
    cfg = PlannerConfig(give_way=True, progress_time=2.0, recovery_wait=1.0)
    rec = Recovery(cfg, 2, "cpu")
    pose = torch.zeros(2, 3)
    rec.reset(torch.ones(2, dtype=torch.bool), pose[:, :2], torch.zeros(2))
    beams = 360
    angles = torch.arange(beams) * (2 * torch.pi / beams) - torch.pi
    dt, log, retry_t = 0.1, [], [None, None]
    for k in range(int(20 / dt)):
        t = torch.full((2,), k * dt)
        # a wall along y = -0.7 (0.3 m right of the robot's disc at y = 0): range along each beam to it
        wall = -0.7 - pose[:, 1:2]
        direction = torch.sin(pose[:, 2:3] + angles)
        ranges = torch.where(direction < -1e-6, wall / direction, torch.full_like(direction, 3.0)).clamp(max=3.0)
        ranges[1] = 3.0  # row 1: open space, nothing to stop its drive but give_way_distance
        hold, ev = rec.update(pose[:, :2], t, torch.ones(2, dtype=torch.bool))
        steer, cmd = rec.give_way(pose, ranges, t)
        for i in range(2):
            if int(ev[i]) == RETRY and retry_t[i] is None:
                retry_t[i] = k * dt
        assert bool(hold[steer].all())  # the manoeuvre replaces the held (zero) command only
        cmd = torch.where(steer.unsqueeze(-1), cmd, torch.zeros_like(cmd))
        log.append((k * dt, rec.phase.clone(), pose.clone()))
        v, w = cmd[:, 0], cmd[:, 1]  # ideal unicycle, no acceleration limits
        pose = torch.stack((pose[:, 0] + v * torch.cos(pose[:, 2]) * dt, pose[:, 1] + v * torch.sin(pose[:, 2]) * dt,
                            pose[:, 2] + w * dt), -1)
    phases = [int(p[0]) for _, p, _ in log]
    assert phases[19] == 0 and phases[20] == 2  # the progress check fails at 2 s: the turn begins
    assert {2, 3, 4} <= set(phases)
    done_t = next(t for t, p, _ in log[21:] if int(p[0]) == 0)
    end = log[int(done_t / dt)][2]
    # row 0 stopped its drive with the wall give_way_clearance (+ one cycle's travel) from its disc
    assert -0.7 + 0.4 + 0.1 - 0.02 <= float(end[0, 1]) <= -0.7 + 0.4 + 0.1 + 0.02
    assert abs(float(end[0, 2])) <= 0.1  # heading restored
    assert retry_t[0] is not None and abs(retry_t[0] - (done_t + 1.0)) <= 0.1 + 1e-6  # the wait follows it
    # row 1 (nothing on its right) drove give_way_distance along the turned heading
    far = next(p for t, ph, p in log[21:] if int(ph[1]) == 4)
    assert 0.95 <= float(torch.linalg.vector_norm(far[1, :2])) <= 1.0 + 0.15 * dt + 1e-6


def test_give_way_is_off_by_default_and_checked():
    rec = Recovery(PlannerConfig(), 1, "cpu")
    steer, cmd = rec.give_way(torch.zeros(1, 3), torch.full((1, 360), 3.0), torch.zeros(1))
    assert not steer.any() and not cmd.any()
    with pytest.raises(ValueError, match="planner.give_way_turn"):
        PlannerConfig(give_way=True, give_way_turn=4.0).validate()
    with pytest.raises(ValueError, match="planner.give_way_clearance"):
        PlannerConfig(give_way_clearance=0.0).validate()


def test_a_give_way_that_cannot_move_ends_after_its_time_budget():
    """A robot that never turns (held by something the state machine cannot see) leaves the manoeuvre after
    2 turn / turn_rate + distance / speed + 2 s and then waits and retries as usual."""
    cfg = PlannerConfig(give_way=True, progress_time=2.0, recovery_wait=1.0)
    rec = Recovery(cfg, 1, "cpu")
    pose = torch.zeros(1, 3)
    rec.reset(torch.ones(1, dtype=torch.bool), pose[:, :2], torch.zeros(1))
    budget = 2 * 0.7 / 1.0 + 1.0 / 0.15 + 2.0
    events = []
    for k in range(int(20 / 0.1)):
        t = torch.full((1,), k * 0.1)
        _, ev = rec.update(pose[:, :2], t, torch.ones(1, dtype=torch.bool))
        steer, _ = rec.give_way(pose, torch.full((1, 360), 3.0), t)
        if int(ev[0]) != NONE:
            events.append((round(k * 0.1, 1), int(ev[0])))
    assert events[0] == (2.0, RECOVERY)
    retry = next(t for t, e in events if e == RETRY)
    assert abs(retry - (2.0 + budget + 1.0)) <= 0.1 + 1e-6
