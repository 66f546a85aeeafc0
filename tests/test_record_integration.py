"""Recording a real evaluation batch: simulator trace -> EpisodeRecord -> MCAP / .rrd, and back."""

import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

from sfw_rl.envs.config import EnvConfig
from sfw_rl.envs.rollout import constant_weights, run_episodes
from sfw_rl.envs.sfw_env import EnvParts, SFWEnv
from sfw_rl.envs.trace import EpisodeTrace
from sfw_rl.record import read_episode
from sfw_rl.record.from_batch import MAX_CANDIDATES, episode_records, write_batch
from sfw_rl.results.metrics import episode_metrics
from sfw_rl.sim.world import PedestrianSpec, Randomisation, load_world
from tests.test_record import _rrd_steps

METHODS = ["sfw", "static_best"]
CONFIG = {"planner": {"v_max": 0.6}, "seed": 0}


@pytest.fixture(scope="module")
def run():
    """Two short episodes on the default world, chosen so that both end with an event within 8 agent steps.

    Row 0 is ``crossing`` with a 1.5 s time limit (timeout); row 1 is ``passing`` with a person standing
    on the robot's start (collision with person 1 at the first step). No randomisation, so the rows
    are the same on every run.
    """
    world = load_world("default")
    crossing = replace(world.scenario("crossing"), time_limit=1.5, randomisation=Randomisation())
    passing = world.scenario("passing")
    blocker = PedestrianSpec(start=(1.5, 1.2), waypoints=((1.5, 1.2),), behaviour="static")
    passing = replace(passing, pedestrians=(passing.pedestrians[0], blocker), randomisation=Randomisation())
    parts = EnvParts(world=world, scenarios=[crossing, passing], env=EnvConfig(batch_size=2))
    env = SFWEnv(parts, trace=True, trace_candidates=True, clamp_actions=False)
    batch = run_episodes(env, constant_weights(torch.tensor([1.0, 0.6, 0.8, 2.0, 2.0])), torch.tensor([0, 1]),
                         max_agent_steps=8)
    assert batch.timeout.tolist() == [True, False] and batch.collision.tolist() == [False, True]
    return env, batch, episode_metrics(batch)


def valid_steps(batch, key: str, row: int) -> np.ndarray:
    """The row's valid snapshots of trace field ``key`` (``reward/<term>`` for a reward term)."""
    tr = batch.trace
    x = tr.rewards[key.removeprefix("reward/")] if key.startswith("reward/") else getattr(tr, key)
    return x[batch.valid[:, row], row].numpy()


def test_records_hold_each_rows_valid_steps_events_and_metrics(run):
    env, batch, metrics = run
    records = episode_records(batch, METHODS, metrics, CONFIG)
    assert [r.num_steps for r in records] == batch.valid.sum(0).tolist()
    assert records[1].num_steps < records[0].num_steps  # the collided row stops early
    for row, record in enumerate(records):
        np.testing.assert_array_equal(record.robot_pose, valid_steps(batch, "pose", row))
        np.testing.assert_array_equal(record.weights, valid_steps(batch, "weights", row))
        np.testing.assert_array_equal(record.rewards["total"], valid_steps(batch, "reward/total", row))
        assert record.meta == {"world": "default", "scenario": ["crossing", "passing"][row],
                               "method": METHODS[row], "row": row, "seed": 0, "config": CONFIG}
        assert record.metrics["min_dist_people"] == pytest.approx(float(metrics["min_dist_people"][row]),
                                                                  nan_ok=True)
        np.testing.assert_array_equal(record.candidate_costs[:-1], valid_steps(batch, "candidate_costs", row)[:-1])
    assert [text for _, text in records[0].events] == ["timeout (time limit 1.5 s)"]
    assert records[0].events[0][0] == pytest.approx(1.5, abs=1e-5)
    assert [text for _, text in records[1].events] == ["collision with person 1"]
    assert records[0].metrics["timeout"] == 1.0 and records[1].metrics["collision"] == 1.0
    # the default world's pillar is drawn as a polygon next to the wall segments
    assert len(records[0].walls) > env.sim.wt.segments.shape[0]


def test_write_batch_files_read_back_and_verify(run, tmp_path):
    env, batch, metrics = run
    paths = write_batch(batch, tmp_path / "recordings", mcap=True, rrd=True, methods=METHODS,
                        metrics=metrics, meta=CONFIG)
    assert [p.name for p in paths] == ["default_crossing_sfw_0.mcap", "default_crossing_sfw_0.rrd",
                                       "default_passing_static_best_1.mcap", "default_passing_static_best_1.rrd"]

    result = read_episode(paths[0])
    assert result.complete and result.steps == int(batch.valid[:, 0].sum())
    got = result.record
    np.testing.assert_allclose(got.robot_pose, valid_steps(batch, "pose", 0), atol=1e-6, rtol=0)
    np.testing.assert_allclose(got.weights, valid_steps(batch, "weights", 0), atol=1e-6, rtol=0)
    # the cheapest MAX_CANDIDATES of every planner cycle, except the final state's, which never planned
    cheapest = np.sort(valid_steps(batch, "candidate_costs", 0), axis=-1)[:, :MAX_CANDIDATES]
    np.testing.assert_allclose(got.candidate_costs[:-1], cheapest[:-1])
    assert got.candidates.shape[1] == MAX_CANDIDATES and np.isinf(got.candidate_costs[-1]).all()
    first = np.argsort(valid_steps(batch, "candidate_costs", 0)[0], kind="stable")[:MAX_CANDIDATES]
    np.testing.assert_allclose(got.candidates[0], valid_steps(batch, "candidates", 0)[0, first], atol=1e-6)
    assert [text for _, text in got.events] == ["timeout (time limit 1.5 s)"]
    assert got.metrics["timeout"] == 1.0 and "avg_speed" in got.metrics
    assert got.meta["config"] == CONFIG and got.meta["method"] == "sfw"
    assert [text for _, text in read_episode(paths[2]).record.events] == ["collision with person 1"]

    cli = Path(sys.executable).with_name("rerun")
    if not cli.exists():
        pytest.skip(f"rerun CLI not found next to {sys.executable}")
    verify = subprocess.run([cli, "rrd", "verify", paths[1]], capture_output=True, text=True, timeout=60)
    assert verify.returncode == 0, verify.stdout + verify.stderr
    steps = _rrd_steps(paths[1])
    assert len(steps["/world/robot"]) == result.steps and len(steps["/world/candidates"]) == result.steps
    assert len(steps["/events"]) == 1


def test_write_batch_limits_and_rejects_bad_input(run, tmp_path):
    env, batch, _ = run
    assert [p.name for p in write_batch(batch, tmp_path, max_episodes=1)] == ["default_crossing_0.mcap"]
    assert [p.name for p in write_batch(batch, tmp_path, rows=[1])] == ["default_passing_1.mcap"]
    assert write_batch(batch, tmp_path, mcap=False) == []
    # evaluation without candidate tracing (trace=True only) still records, just without the fans
    bare = replace(batch, trace=batch.trace.without_candidates())
    (path,) = write_batch(bare, tmp_path / "bare", max_episodes=1)
    assert read_episode(path).record.candidates is None
    with pytest.raises(ValueError, match="methods has 1 entries"):
        episode_records(batch, methods=["sfw"])
    with pytest.raises(ValueError, match=r"metrics\['x'\] has shape \(3,\)"):
        episode_records(batch, metrics={"x": torch.zeros(3)})
    with pytest.raises(ValueError, match="row 2 is not in the batch"):
        episode_records(batch, rows=[2])


def test_the_batch_alone_carries_what_a_recording_needs(run):
    """Recordings, metrics and row selections read only the batch (trace + scene): resetting the env that
    produced it to other scenarios, with other people, changes none of them."""
    env, batch, metrics = run
    before = episode_records(batch, METHODS, metrics, CONFIG)
    env.fixed_scenarios = torch.tensor([1, 1])
    env.reset()
    env.fixed_scenarios = None
    after = episode_records(batch, METHODS, episode_metrics(batch), CONFIG)
    for a, b in zip(before, after, strict=True):
        np.testing.assert_array_equal(a.people_radius, b.people_radius)
        np.testing.assert_array_equal(a.robot_pose, b.robot_pose)
        assert a.events == b.events and a.meta == b.meta and a.metrics.keys() == b.metrics.keys()
    assert batch.names == ["crossing", "passing"] and batch.scene.world == "default"
    # a selection keeps every trace field, reward terms and candidates included, row for row
    one = batch.select(torch.tensor([1]))
    assert one.names == ["passing"] and one.trace.candidates.shape[1] == 1
    np.testing.assert_array_equal(one.trace.rewards["total"][:, 0], batch.trace.rewards["total"][:, 1])
    np.testing.assert_array_equal(one.valid[:, 0], batch.valid[:, 1])
    with pytest.raises(KeyError, match="unknown snapshot keys"):
        EpisodeTrace.stack([{"t": torch.zeros(2), "speed": torch.zeros(2)}])
