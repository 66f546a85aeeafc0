"""The TorchRL env: specs, observation layout, partial resets, reward terms, and collector use."""

import math

import pytest
import torch
from torchrl.collectors import Collector
from torchrl.envs.utils import check_env_specs

from sfw_rl.envs.config import EnvConfig, RewardConfig, WeightsConfig
from sfw_rl.envs.observation import OBS_SIZE
from sfw_rl.envs.reward import reward_terms
from sfw_rl.envs.rollout import constant_weights, run_episodes
from sfw_rl.envs.sfw_env import EnvParts, SFWEnv
from sfw_rl.sim.world import load_world, parse_world
from tests.conftest import room_world


def make(batch=4, **env_kw):
    parts = EnvParts(world=load_world("default"), env=EnvConfig(batch_size=batch, **env_kw))
    return SFWEnv(parts)


def test_check_env_specs_passes():
    env = make()
    check_env_specs(env)
    assert env.observation_spec["observation"].shape == (4, OBS_SIZE + 3) == (4, 62)  # + v, w, stalled time
    paper = make(observe_motion=False)
    check_env_specs(paper)
    assert paper.observation_spec["observation"].shape == (4, OBS_SIZE) == (4, 59)
    assert torch.allclose(env.action_spec.space.low[0], torch.tensor([0.1, 0.1, 0.1, 0.5, 0.5]))


def test_motion_features_follow_the_robot_and_count_the_stall():
    # stall_speed 10 m/s: the robot always counts as still, so one agent step (5 planner cycles of 0.1 s)
    # adds 0.5 s; stall_speed 0: it never does. v and w are the simulator's own
    for stall_speed, want in ((10.0, 0.5), (0.0, 0.0)):
        env = make(batch=2, stall_speed=stall_speed, stall_scale=4.0)
        env.reset()
        td = env.step(env.reset().set("action", torch.tensor([[1.0, 0.6, 0.8, 2.0, 2.0]] * 2)))["next"]
        raw, norm = td["observation_raw"], td["observation"]
        assert raw[:, 61].tolist() == pytest.approx([want, want], abs=1e-5)
        assert norm[:, 61].tolist() == pytest.approx([want / 4.0 * 2 - 1] * 2, abs=1e-5)
        vel = env.sim.state.vel
        assert torch.allclose(raw[:, 59:61], vel)
        assert torch.allclose(norm[:, 59], vel[:, 0] / 0.6) and torch.allclose(norm[:, 60], vel[:, 1] / 1.5)
    assert float(vel[:, 0].abs().max()) > 0.05  # the robot did move: the second case is not vacuous


def test_the_trace_keeps_the_stall_clock_of_every_planner_cycle():
    # still from the start (stall_speed 10 m/s): 0.1 s more at each of the 5 cycles of an agent step, counted
    # before the cycle is recorded; never still (stall_speed 0): 0
    for stall_speed, want in ((10.0, [0.1, 0.2, 0.3, 0.4, 0.5]), (0.0, [0.0] * 5)):
        parts = EnvParts(world=load_world("default"), env=EnvConfig(batch_size=2, stall_speed=stall_speed))
        env = SFWEnv(parts, trace=True)
        env.step(env.reset().set("action", torch.tensor([[1.0, 0.6, 0.8, 2.0, 2.0]] * 2)))
        got = torch.stack([snap["stalled"] for snap in env.snapshots])  # [5 cycles, 2 rows]
        assert got[:, 0].tolist() == pytest.approx(want, abs=1e-5) and torch.equal(got[:, 0], got[:, 1])


def test_observation_layout_and_normalisation():
    env = make(batch=2)
    td = env.reset()
    raw, norm = td["observation_raw"], td["observation"]
    st = env.sim.state
    goal_dist = torch.linalg.vector_norm(st.goal - st.pose[:, :2], dim=-1)
    assert torch.allclose(raw[:, 1], goal_dist)
    assert torch.allclose(raw[:, 2:7], torch.tensor([1.0, 0.6, 0.8, 2.0, 2.0]).expand(2, 5))
    lidar = raw[:, 23:59]
    assert (lidar <= 3.0 + 1e-6).all() and (lidar >= 0).all()
    assert torch.equal(raw[:, 59:], torch.zeros(2, 3))  # at rest, not stalled yet
    assert norm.abs().max() <= 1.0 + 1e-5
    people = raw[:, 7:23].reshape(2, 4, 4)
    assert (people[..., 1] <= 5.0 + 1e-6).all()  # padded or seen within 5 m


def test_partial_reset_only_touches_masked_rows():
    env = make(batch=4)
    td = env.reset()
    td["action"] = env.action_spec.rand()
    td = env.step(td)["next"]
    before = env.sim.state.clone()
    td["_reset"] = torch.tensor([[True], [False], [False], [True]])
    env.reset(td)
    after = env.sim.state
    assert torch.equal(after.pose[1:3], before.pose[1:3])
    assert (after.t[[0, 3]] == 0).all() and (after.t[[1, 2]] > 0).all()


def test_reward_terms_by_hand():
    cfg = RewardConfig()
    one = torch.ones(1)
    t = reward_terms(cfg, prev_local_dist=2.0 * one, local_dist=1.7 * one, pose=torch.tensor([[0.0, 0.0, 0.0]]),
                     local_goal=torch.tensor([[0.0, 1.0]]), v=0.3 * one, v_max=0.6, lidar_min=1.5 * one,
                     lidar_max=3.0, person_dist=2.0 * one, social_work=0.2 * one, collided=torch.tensor([False]),
                     reached=torch.tensor([False]), timed_out=torch.tensor([False]))
    assert t["r_d"].item() == pytest.approx(10 * 0.3, abs=1e-5)
    assert t["r_h"].item() == pytest.approx(0.4 * (1 - 2 * math.sqrt(0.5)), abs=1e-5)
    assert t["r_v"].item() == pytest.approx(0.8 * -0.5, abs=1e-5)
    assert t["r_o"].item() == pytest.approx(2 * -0.5, abs=1e-5)
    assert t["r_p"].item() == pytest.approx(-2 * 0.5, abs=1e-5)
    assert t["r_s"].item() == pytest.approx(-2.5 * 0.2, abs=1e-5)
    total = sum(t[k] for k in ("r_d", "r_h", "r_v", "r_o", "r_p", "r_s")).item()
    assert t["reward"].item() == pytest.approx(total, abs=1e-5)
    collided = reward_terms(cfg, 2.0 * one, 1.7 * one, torch.zeros(1, 3), torch.tensor([[0.0, 1.0]]), one * 0.3,
                            0.6, one, 3.0, one, one, torch.tensor([True]), torch.tensor([False]),
                            torch.tensor([False]))
    assert collided["reward"].item() == -400.0


def test_static_sfw_reaches_goal_in_the_corridor_and_info_is_reported():
    env = make(batch=1)
    res = run_episodes(env, constant_weights(torch.tensor([1.0, 0.6, 0.8, 2.0, 2.0])), torch.tensor([0]))
    assert res.success.item(), "static SFW should cross the empty-ish corridor of the default world"
    assert not res.timeout.item() and not res.collision.item()  # the outcomes are exclusive
    assert 0 < res.time.item() < res.time_limit.item()
    # arrived: the final pose is within the goal tolerance
    final = env.sim.state.pose[0, :2]
    assert torch.linalg.vector_norm(final - res.goal[0]).item() <= env.sim.cfg.goal_tolerance + 1e-6


def _two_timeouts_batch():
    """Two rows whose episodes time out after 2 and 3 agent steps (1.0 s and 1.5 s at 0.5 s a step), 8
    steps collected with auto-reset: each row ends and restarts on its own."""
    data = room_world(scenarios={
        "short": {"robot": {"start": [2.0, 3.0, 0.0], "goal": [8.0, 3.0]}, "time_limit": 1.0},
        "long": {"robot": {"start": [2.0, 7.0, 0.0], "goal": [8.0, 7.0]}, "time_limit": 1.5},
    })
    env = SFWEnv(EnvParts(world=parse_world(data), env=EnvConfig(batch_size=2)))
    env.fixed_scenarios = torch.tensor([0, 1])  # row 0 always "short", row 1 always "long"
    collector = Collector(env, policy=None, frames_per_batch=16, total_frames=16)
    batch = next(iter(collector))
    collector.shutdown()
    return batch


DONE = torch.tensor([[False, True] * 4, [False, False, True] * 2 + [False, False]])


def test_collector_resets_only_the_rows_whose_episode_ended():
    batch = _two_timeouts_batch()
    assert batch.shape == (2, 8)
    done = batch["next", "done"].squeeze(-1)
    assert torch.equal(done, DONE)
    assert torch.equal(batch["next", "truncated"].squeeze(-1), DONE)  # a time-out truncates, not terminates
    assert not batch["next", "terminated"].any()
    assert torch.equal(batch["next", "info", "timeout"].squeeze(-1).bool(), DONE)
    # the clock restarts after each end (steps that did not end the episode: 0.5 s per agent step)
    t_next = batch["next", "info", "episode_time"].squeeze(-1)
    assert t_next[0][~DONE[0]].tolist() == pytest.approx([0.5] * 4, abs=1e-5)
    assert t_next[1][~DONE[1]].tolist() == pytest.approx([0.5, 1.0, 0.5, 1.0, 0.5, 1.0], abs=1e-5)
    # the step after an end starts from the reset observation: the goal straight ahead, 6 m away, initial weights
    obs = batch["observation_raw"]
    for row, steps in ((0, (0, 2, 4, 6)), (1, (0, 3, 6))):
        for k in steps:
            assert obs[row, k, :2].tolist() == pytest.approx([0.0, 6.0], abs=1e-5), (row, k)
            assert obs[row, k, 2:7].tolist() == pytest.approx([1.0, 0.6, 0.8, 2.0, 2.0]), (row, k)
    # mid-episode steps do not: row 1 is still driving when row 0 restarts
    assert obs[1, 2, 1].item() < 6.0 - 0.05 and obs[1, 7, 1].item() < 6.0 - 0.05
    keys = {k if isinstance(k, str) else k[-1] for k in batch.keys(include_nested=True)}
    assert {"next", "info", "r_d"} <= keys


def test_collector_keeps_the_episode_time_of_the_ending_step():
    t_next = _two_timeouts_batch()["next", "info", "episode_time"].squeeze(-1)
    assert t_next[0].tolist() == pytest.approx([0.5, 1.0] * 4, abs=1e-5)
    assert t_next[1].tolist() == pytest.approx([0.5, 1.0, 1.5] * 2 + [0.5, 1.0], abs=1e-5)


def test_bad_weights_config_is_refused():
    parts = EnvParts(world=load_world("default"), weights=WeightsConfig(low=[0.1, 0.1, 2.0, 0.5, 0.5]))
    with pytest.raises(ValueError, match=r"weights.low\[2\] \(velocity\) = 2.0 is above weights.high\[2\]"):
        SFWEnv(parts)


def test_planner_rate_must_divide_agent_step():
    parts = EnvParts(world=load_world("default"), env=EnvConfig(batch_size=1, agent_period=0.55))
    with pytest.raises(ValueError, match="env.agent_period"):
        SFWEnv(parts)


def test_the_env_leaves_its_callers_config_alone():
    """The env seeds its simulator from ``parts.seed`` on a copy of ``parts.sim``: two envs built from one
    config with different seeds neither change it nor share their draws."""
    parts = EnvParts(world=load_world("default"), env=EnvConfig(batch_size=2), seed=7)
    before = parts.sim.seed
    a = SFWEnv(parts)
    b = SFWEnv(EnvParts(world=parts.world, sim=parts.sim, env=parts.env, seed=8))
    assert parts.sim.seed == before and (a.sim.cfg.seed, b.sim.cfg.seed) == (7, 8)


def test_the_evaluation_path_needs_a_traced_env():
    from sfw_rl.envs.rollout import evaluate_episodes

    env = SFWEnv(EnvParts(world=load_world("default"), env=EnvConfig(batch_size=1)))
    with pytest.raises(ValueError, match="must trace"):
        evaluate_episodes(env, constant_weights(torch.tensor([1.0, 0.6, 0.8, 2.0, 2.0])), torch.zeros(1).long())
