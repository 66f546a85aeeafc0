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
from sfw_rl.sim.world import load_world


def make(batch=4, **env_kw):
    parts = EnvParts(world=load_world("default"), env=EnvConfig(batch_size=batch, **env_kw))
    return SFWEnv(parts)


def test_check_env_specs_passes():
    env = make()
    check_env_specs(env)
    assert env.observation_spec["observation"].shape == (4, OBS_SIZE) == (4, 59)
    assert torch.allclose(env.action_spec.space.low[0], torch.tensor([0.1, 0.1, 0.1, 0.5, 0.5]))


def test_observation_layout_and_normalisation():
    env = make(batch=2)
    td = env.reset()
    raw, norm = td["observation_raw"], td["observation"]
    st = env.sim.state
    goal_dist = torch.linalg.vector_norm(st.goal - st.pose[:, :2], dim=-1)
    assert torch.allclose(raw[:, 1], goal_dist)
    assert torch.allclose(raw[:, 2:7], torch.tensor([1.0, 0.6, 0.8, 2.0, 2.0]).expand(2, 5))
    assert (raw[:, -36:] <= 3.0 + 1e-6).all() and (raw[:, -36:] >= 0).all()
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
    assert res.success.all() or res.timeout.any() or res.collision.any()
    assert res.time.item() > 0
    assert res.success.item(), "static SFW should cross the empty-ish corridor of the default world"


def test_collector_collects_frames_with_partial_resets():
    env = make(batch=2)
    policy_env = make(batch=2)
    collector = Collector(env, policy=None, frames_per_batch=8, total_frames=16)
    got = 0
    for batch in collector:
        assert set(("next", "info", "r_d")) <= {k if isinstance(k, str) else k[-1]
                                                 for k in batch.keys(include_nested=True)}
        got += batch.numel()
    collector.shutdown()
    assert got == 16
    del policy_env


def test_bad_weights_config_is_refused():
    parts = EnvParts(world=load_world("default"), weights=WeightsConfig(low=[0.1, 0.1, 2.0, 0.5, 0.5]))
    with pytest.raises(ValueError, match=r"weights.low\[2\] \(velocity\) = 2.0 is above weights.high\[2\]"):
        SFWEnv(parts)


def test_planner_rate_must_divide_agent_step():
    parts = EnvParts(world=load_world("default"), env=EnvConfig(batch_size=1, agent_period=0.55))
    with pytest.raises(ValueError, match="env.agent_period"):
        SFWEnv(parts)
