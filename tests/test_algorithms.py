"""``agent=td3`` and ``agent=ppo``: TorchRL's TD3Loss / ClipPPOLoss driven by the same trainer as SAC.

TD3: the unit-box action map, n-step rows reaching TD3Loss's target as gamma**steps, the delayed actor and
target updates. PPO: one collected batch learnt from (log-probabilities recorded, GAE computed, both
networks moved). Both: a training run end to end, its best.pt loaded for evaluation and exported with
parity, an exact state round trip for ``resume=``, and config errors in one line.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from tensordict import TensorDict
from torchrl.collectors import Collector
from torchrl.data import Bounded
from torchrl.envs.utils import ExplorationType, set_exploration_type

from sfw_rl.agent.config import AgentConfig, TD3Config
from sfw_rl.agent.ppo import PPOAlgorithm
from sfw_rl.agent.td3 import TD3Algorithm
from sfw_rl.config import register, validate_train
from sfw_rl.export.exporter import ExportConfig, export
from sfw_rl.runs.checkpoint import CheckpointError, load_checkpoint
from sfw_rl.runs.policy_io import load_policy_and_config
from sfw_rl.train import Trainer, make_env, train_parts, validation_world_warnings
from tests.test_resume import assert_tree_equal

ROOT = Path(__file__).resolve().parents[1]
LOW, HIGH = torch.tensor([0.75, 0.1, 0.5, 0.5, 0.0]), torch.tensor([2.25, 0.5, 1.5, 1.5, 2.0])
SPEC = Bounded(low=LOW, high=HIGH, shape=(5,))
OBS = 12


def config(*overrides: str):
    register()
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        return OmegaConf.to_object(compose("train", overrides=["+experiment=smoke", "collector.kind=single",
                                                               "evaluation.baseline=false", "logger=none",
                                                               *overrides]))


def replay_batch(n: int, gamma: float, seed: int = 0) -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(seed)
    steps = torch.randint(1, 4, (n,), generator=g)
    return {"observation": torch.randn(n, OBS, generator=g),
            "action": LOW + (HIGH - LOW) * torch.rand(n, 5, generator=g),
            "reward": torch.randn(n, generator=g),
            "next_observation": torch.randn(n, OBS, generator=g),
            "terminated": torch.rand(n, generator=g) < 0.3,
            "discount": gamma ** steps.float()}


def td3(**kw) -> TD3Algorithm:
    torch.manual_seed(0)
    return TD3Algorithm(AgentConfig(algorithm="td3", hidden=[16, 16], gamma=0.9, td3=TD3Config(**kw)), OBS, SPEC)


def test_td3_acts_in_the_unit_box_mapped_onto_the_weight_ranges():
    algo = td3(exploration_noise=0.5)
    obs = TensorDict({"observation": 3 * torch.randn(256, OBS)}, [256])
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        a = algo.actor(obs.clone())
        again = algo.policy.actor(obs.clone())  # the collectors' copy, noise off in evaluation
    assert torch.allclose(a["action"], (HIGH + LOW) / 2 + (HIGH - LOW) / 2 * torch.tanh(a["loc"]), atol=1e-6)
    assert torch.equal(again["action"], a["action"])
    with set_exploration_type(ExplorationType.RANDOM):
        noisy = algo.policy.actor(obs.clone())["action"]
    assert ((noisy >= LOW - 1e-6) & (noisy <= HIGH + 1e-6)).all()
    spread = (noisy - a["action"]).std(0) / ((HIGH - LOW) / 2)  # noise in half-ranges, clipped at the box
    assert (spread > 0.2).all() and (spread < 0.6).all()
    # the replay's weights go back to the unit box: the bounds to -1 and +1
    td = algo.as_tensordict(replay_batch(4, 0.9) | {"action": torch.stack([LOW, HIGH, LOW, HIGH])})
    assert torch.allclose(td["action_unit"], torch.tensor([-1.0, 1.0, -1.0, 1.0]).unsqueeze(-1).expand(4, 5))


def test_td3_target_discounts_each_row_by_its_own_steps():
    """n-step rows (discount gamma**k, k = 1..3 mixed) reach TD3Loss's TD(0) target as steps_to_next_obs:
    target = r + gamma**k * (1 - terminated) * min_i Q'_i(s', a')."""
    algo = td3(policy_noise=0.0)
    batch = replay_batch(64, 0.9)
    td = algo.as_tensordict(batch)
    assert torch.equal(td["steps_to_next_obs"].squeeze(-1), (batch["discount"].log() / math.log(0.9)).round())
    _, meta = algo.loss.value_loss(td)
    expected = batch["reward"] + batch["discount"] * (~batch["terminated"]).float() * meta["next_state_value"]
    assert torch.allclose(meta["target_value"], expected, atol=1e-5)


def test_td3_moves_the_actor_and_targets_every_policy_delay_steps():
    algo = td3(policy_delay=2)
    actor0 = [p.detach().clone() for p in algo.actor.parameters()]
    critic0 = [p.detach().clone() for p in algo.critic_params]
    target0 = [p.detach().clone() for p in algo.loss.target_qvalue_network_params.flatten_keys().values()]
    algo.update(replay_batch(32, 0.9, seed=1))
    assert all(torch.equal(p, q) for p, q in zip(algo.actor.parameters(), actor0, strict=True))
    assert not all(torch.equal(p, q) for p, q in zip(algo.critic_params, critic0, strict=True))
    assert all(torch.equal(p, q) for p, q in
               zip(algo.loss.target_qvalue_network_params.flatten_keys().values(), target0, strict=True))
    out = algo.update(replay_batch(32, 0.9, seed=2))
    assert not all(torch.equal(p, q) for p, q in zip(algo.actor.parameters(), actor0, strict=True))  # the module
    assert not all(torch.equal(p, q) for p, q in
                   zip(algo.loss.target_qvalue_network_params.flatten_keys().values(), target0, strict=True))
    assert torch.isfinite(out).all() and out.shape == (2,)


def test_ppo_learns_from_a_collected_batch():
    cfg = config("agent=ppo", "agent.ppo.epochs=2", "agent.ppo.minibatch_size=16")
    torch.manual_seed(0)
    parts = train_parts(cfg)
    env = make_env(parts)
    algo = PPOAlgorithm(cfg.agent, env.obs_size, env.action_spec)
    batch = next(iter(Collector(env, algo.policy, frames_per_batch=32, total_frames=32)))
    assert "action_log_prob" in batch.keys()
    before = [p.detach().clone() for p in [*algo.actor_params, *algo.critic_params]]
    logs = algo.learn(batch)
    assert algo.updates == 2 * 2  # two epochs of two 16-row minibatches
    assert {"loss_objective", "loss_critic", "loss_entropy"} <= set(logs) and all(map(math.isfinite, logs.values()))
    after = [*algo.actor_params, *algo.critic_params]
    assert all(not torch.equal(p, q) for p, q in zip(after, before, strict=True))


@pytest.mark.integration
@pytest.mark.parametrize("algorithm", ["td3", "ppo"])
def test_training_run_loads_exports_and_resumes(tmp_path, algorithm):
    cfg = config(f"agent={algorithm}", "agent.ppo.epochs=2", "agent.ppo.minibatch_size=16")
    run = tmp_path / "run"
    summary = Trainer(cfg, run).run()
    assert summary["frames"] == 128 and summary["updates"] > 0
    # best.pt is the algorithm's own actor, rebuilt from its config
    actor, saved = load_policy_and_config(run / "checkpoints" / "best.pt")
    assert saved["agent"]["algorithm"] == algorithm
    trained = Trainer(cfg, tmp_path / "again")
    trained.restore(run)
    # resume: every learner part (networks, targets, optimisers, TD3's step count) equals the checkpoint's
    ckpt = load_checkpoint(run / "checkpoints")
    for key in ("algorithm", "agent", "actor", "torch_rng"):
        assert_tree_equal(trained.state()[key], ckpt[key], key)
    obs = TensorDict({"observation": torch.randn(8, trained.obs_size)}, [8])
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        a = actor(obs.clone())["action"]
    low, high = torch.tensor(saved["weights"]["low"]), torch.tensor(saved["weights"]["high"])
    assert ((a >= low) & (a <= high)).all()
    assert trained.frames == 128 and (trained.buffer is None) == (algorithm == "ppo")
    # the export reads it like a SAC actor: same map, parity on 1,000 raw observations
    out = export(ExportConfig(checkpoint=str(run / "checkpoints" / "best.pt"), format="torchscript"), tmp_path / "x")
    assert out["max_abs_diff"] < 1e-5
    assert json.loads(Path(out["sidecar"]).read_text())["source"]["algorithm"] == algorithm


@pytest.mark.integration
def test_resume_refuses_a_checkpoint_of_another_algorithm(tmp_path):
    run = tmp_path / "run"
    Trainer(config("agent=td3", "collector.total_frames=64"), run).run()
    with pytest.raises(CheckpointError, match="agent.algorithm=td3"):
        Trainer(config(), tmp_path / "sac").restore(run)


@pytest.mark.parametrize("overrides, message", [
    (["agent.algorithm=a2c"], "agent.algorithm: expected one of"),
    (["agent=ppo", "collector.kind=multi_async"], "collector.kind: ppo learns on-policy"),
    (["agent=ppo", "agent.n_steps=3"], "agent.n_steps: ppo's GAE"),
    (["agent=td3", "agent.td3.policy_delay=0"], "agent.td3.policy_delay"),
    (["agent=td3", "agent.compile=true"], "agent.compile: only the sac update"),
])
def test_bad_algorithm_settings_fail_in_one_line(overrides, message):
    with pytest.raises(ValueError, match=message):
        validate_train(config(*overrides))


@pytest.mark.parametrize("experiment", sorted(p.stem for p in (ROOT / "conf" / "experiment").glob("*.yaml")))
def test_every_experiment_composes_and_validates(experiment):
    """Each shipped experiment composes into the schema and passes the range checks (a key renamed in a
    schema, or a bad value, fails here rather than minutes into a run)."""
    register()
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        cfg = OmegaConf.to_object(compose("train", overrides=[f"+experiment={experiment}"]))
    validate_train(cfg)
    assert validation_world_warnings(cfg) == []  # every experiment validates in the world it trains in
    assert cfg.name == experiment
    if experiment == "sac_ratio1":  # one update per frame, with the compiled update (README "Benchmarks")
        assert cfg.agent.updates_per_batch == cfg.collector.frames_per_batch and cfg.agent.compile


def test_a_run_trained_in_a_world_of_ones_own_says_where_it_validates(tmp_path):
    """``scenario.world`` alone moves training, not the validation set (``evaluation.scenario``, a group of
    its own), so best.pt would be chosen in the paper's world: the run says so, with the override to add."""
    shutil.copy(ROOT / "worlds" / "rooms.yaml", tmp_path / "mine.yaml")
    mine = str(tmp_path / "mine.yaml")
    register()
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        cfg = OmegaConf.to_object(compose("train", overrides=["+experiment=sac_default", f"scenario.world={mine}",
                                                               "scenario.generator.holdout=[]"]))
        (line,) = validation_world_warnings(cfg)
        paper = ROOT / "worlds" / "paper_train.yaml"
        assert line == (f"training in {tmp_path / 'mine.yaml'} but validating in {paper} "
                        "(best.pt and the learning curve are chosen there); to validate in the training world, add "
                        f"evaluation.scenario.world={mine} evaluation.scenario.generator.holdout=[]")
        cfg = OmegaConf.to_object(compose("train", overrides=["+experiment=sac_default", f"scenario.world={mine}",
                                                               "scenario.generator.holdout=[]",
                                                               f"evaluation.scenario.world={mine}",
                                                               "evaluation.scenario.generator.holdout=[]"]))
        assert validation_world_warnings(cfg) == []
        cfg = OmegaConf.to_object(compose("train", overrides=["+experiment=sac_default",
                                                               "scenario.world=worlds/paper_train.yaml"]))
        assert validation_world_warnings(cfg) == []  # a name and a path of one world are one world
