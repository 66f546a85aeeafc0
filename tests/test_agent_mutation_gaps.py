"""What mutation testing of the SAC update (``agent/sac.py``) and the replay buffer (``agent/replay.py``)
found the fast tests let through: the update's own backward and optimiser step (the loss tests check each
loss's gradient on its own, never the sum the Learner backpropagates nor the step Adam takes), the critic's
initialisation, the actor's scale floor and tanh clamp, the decaying random exploration, the bfloat16 path,
and the buffer's device, undo-file and restore edge cases."""

import math
from pathlib import Path

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn
from torch.utils._python_dispatch import TorchDispatchMode

from sfw_rl.agent.config import AgentConfig
from sfw_rl.agent.replay import MemmapReplay, ReplayBufferError
from sfw_rl.agent.sac import (
    BATCH_KEYS,
    DecayingRandomPolicy,
    EnsembleCritic,
    Learner,
    SACAlgorithm,
)
from tests.test_sac_update import ACT, OBS, SPEC, batch, grad_fn_names, make_sac, rows, torchrl_loss

NO_CLIP = {"actor_max_grad_norm": 0, "critic_max_grad_norm": 0}


def torchrl_batch(b: dict) -> TensorDict:
    return TensorDict({"observation": b["observation"], "action": b["action"],
                       "next": {"observation": b["next_observation"], "reward": b["reward"][:, None],
                                "done": b["terminated"][:, None], "terminated": b["terminated"][:, None]}},
                      batch_size=[b["reward"].shape[0]])


# ---------------------------------------------------------------------------------------------- the update


@pytest.mark.filterwarnings("ignore:No target network updater")  # the reference loss is never stepped
def test_learner_step_backpropagates_what_torchrl_sacloss_does():
    """The gradients one Learner step leaves on every network (actor, both critics, log alpha) equal the
    gradients of TorchRL's summed SACLoss. The per-loss tests cannot see a flipped sign in the summed
    backward (gradient ascent on the critic or alpha), nor a missing detach that lets the alpha loss reach
    the actor, the actor loss reach the critic or alpha, or the target reach the actor. The target critic
    is moved off the critic first (as after any update): at initialisation they are equal, so no test
    could tell the online critic standing in for the target."""
    cfg = AgentConfig(hidden=[32, 32], **NO_CLIP)
    sac = make_sac(cfg)
    with torch.no_grad():
        for p in sac.critic_target.parameters():
            p.add_(0.05 * torch.randn_like(p))
    loss = torchrl_loss(sac, cfg)
    b = batch(32)
    torch.manual_seed(7)
    ref = loss(torchrl_batch(b))
    actor_keys = [("module", "0", "module", *name.split(".")) for name, _ in sac.net.named_parameters()]
    critic_keys = [("module", str(2 * i), kind) for i in range(len(sac.critic.weights)) for kind in ("weight", "bias")]
    ref_params = ([loss.actor_network_params[k] for k in actor_keys]
                  + [loss.qvalue_network_params[k] for k in critic_keys] + [loss.log_alpha])
    ref_grads = torch.autograd.grad(ref["loss_actor"] + ref["loss_qvalue"] + ref["loss_alpha"], ref_params)
    learner = Learner(sac, cfg)
    torch.manual_seed(7)
    out = learner.step(b)
    n_actor = len(actor_keys)
    for p, g in zip(learner.actor_params, ref_grads[:n_actor], strict=True):
        torch.testing.assert_close(p.grad, g, rtol=1e-4, atol=1e-5)
    for i, (w, bias) in enumerate(zip(sac.critic.weights, sac.critic.biases, strict=True)):
        torch.testing.assert_close(w.grad.transpose(1, 2), ref_grads[n_actor + 2 * i], rtol=1e-4, atol=1e-5)
        torch.testing.assert_close(bias.grad.squeeze(1), ref_grads[n_actor + 2 * i + 1], rtol=1e-4, atol=1e-5)
    torch.testing.assert_close(sac.log_alpha.grad, ref_grads[-1], rtol=1e-5, atol=1e-6)
    # the returned row is [loss_actor, loss_qvalue, loss_alpha, alpha, entropy] (entropy = -mean log pi)
    expected = torch.stack([ref[k].detach() for k in ("loss_actor", "loss_qvalue", "loss_alpha", "alpha", "entropy")])
    torch.testing.assert_close(out, expected, rtol=1e-5, atol=1e-5)
    assert all(p.grad is None for p in sac.critic_target.parameters())


def test_first_adam_step_moves_every_network_by_the_configured_lr_downhill():
    """Adam's first step moves each parameter by ``lr * g / (|g| + eps)``, i.e. by ``agent.lr`` against its
    gradient's sign: every optimiser gets ``agent.lr`` (not Adam's default 1e-3), and alpha rises exactly
    when the policy's entropy is below the target ``-action_dim``."""
    lr = 0.01
    cfg = AgentConfig(hidden=[16], lr=lr, **NO_CLIP)
    sac = make_sac(cfg)
    learner = Learner(sac, cfg)
    named = [*learner.actor_params, *learner.critic_params, sac.log_alpha]
    before = [p.detach().clone() for p in named]
    torch.manual_seed(0)
    out = learner.step(batch(32))
    moved = 0
    for p, old in zip(named, before, strict=True):
        big = p.grad.abs() > 1e-3  # where eps = 1e-8 is negligible
        moved += int(big.sum())
        torch.testing.assert_close((p.detach() - old)[big], -lr * p.grad.sign()[big], rtol=1e-3, atol=1e-7)
    assert moved > 100
    entropy, target = out[4].item(), -float(ACT)
    assert sac.log_alpha.item() - math.log(cfg.alpha_init) == pytest.approx(
        lr * math.copysign(1, target - entropy), rel=1e-4)
    assert {g["lr"] for o in learner.optim.values() for g in o.param_groups} == {lr}


def test_learner_checkpoints_name_each_optimiser():
    """The optimiser states are saved under fixed names (``actor``, ``qvalue``, ``alpha``): a renamed key
    would refuse every existing checkpoint."""
    cfg = AgentConfig(hidden=[8])
    assert set(Learner(make_sac(cfg), cfg).state_dict()) == {"actor", "qvalue", "alpha"}
    fixed = AgentConfig(hidden=[8], fixed_alpha=True)
    assert set(Learner(make_sac(fixed), fixed).state_dict()) == {"actor", "qvalue"}


@pytest.mark.parametrize("spec_batch", [(), (3,)])
def test_sac_algorithm_sizes_its_networks_by_the_action_dimension(spec_batch):
    """A batched action spec ([envs, n_act], what the trainer's probe env gives) sizes the critic and the
    target entropy by the action dimension, and one update runs."""
    cfg = AgentConfig(hidden=[8])
    algo = SACAlgorithm(cfg, OBS, SPEC.expand(*spec_batch, ACT))
    assert algo.sac.target_entropy.item() == -ACT
    assert algo.sac.critic.weights[0].shape == (2, OBS + ACT, 8)
    out = algo.update(batch(8))
    assert out.shape == (5,) and torch.isfinite(out).all()


# ---------------------------------------------------------------------------------------------- networks


def test_each_critic_member_is_initialised_like_nn_linear():
    """Every layer of each twin is U(-1/sqrt(fan_in), 1/sqrt(fan_in)) with its own bias per member, as
    ``nn.Linear``: the loss tests copy the weights into TorchRL, so they never see the initialisation."""
    torch.manual_seed(0)
    hidden = [256, 256]
    critic = EnsembleCritic(OBS + ACT, hidden, 2)
    sizes = [OBS + ACT, *hidden, 1]
    for i, (fan_in, fan_out) in enumerate(zip(sizes[:-1], sizes[1:], strict=True)):
        bound = 1 / math.sqrt(fan_in)
        w, b = critic.weights[i].detach(), critic.biases[i].detach()
        assert w.shape == (2, fan_in, fan_out) and b.shape == (2, 1, fan_out)
        assert w.abs().max() <= bound and b.abs().max() <= bound
        assert w.min() < -0.9 * bound and w.max() > 0.9 * bound
        assert w.std().item() == pytest.approx(bound / math.sqrt(3), rel=0.1)
        assert w.mean().abs() < 0.1 * bound
        assert not torch.equal(w[0], w[1]) and not torch.equal(b[0], b[1])
    spread = critic.biases[0].detach()
    assert spread.std().item() == pytest.approx(1 / math.sqrt(3 * (OBS + ACT)), rel=0.15)


def saturated_sac():
    """A SAC whose actor outputs pre-tanh means of +-20 (tanh rounds to +-1 in float32) and the smallest
    scale the actor allows."""
    sac = make_sac(AgentConfig(hidden=[8]))
    last = [m for m in sac.net[0] if isinstance(m, nn.Linear)][-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.copy_(torch.tensor([20.0, -20.0, 20.0, -20.0, 20.0] + [-30.0] * ACT))
    return sac


def test_actor_scale_floor_is_tiny_and_saturated_actions_stay_inside_the_bounds():
    """The actor's scale floor is small (0.01: biased_softplus's own minimum, and ``scale_lb``), so
    the policy can become near-deterministic; a floor of ~1 would keep it noisy forever. Where tanh rounds
    to +-1 the action is still strictly inside the weight range (TorchRL's SafeTanhTransform clamp), and its
    log-probability is finite."""
    sac = saturated_sac()
    obs = torch.randn(64, OBS)
    loc, scale = sac.net(obs)
    assert scale.max() <= 0.0101 and loc.abs().min() == 20
    torch.manual_seed(0)
    action, logp = sac.sample(obs)
    low, high = SPEC.space.low, SPEC.space.high
    assert (action > low).all() and (action < high).all()
    assert (action - low).min() < 1e-5 and (high - action).min() < 1e-5  # it is saturated, at both ends
    assert torch.isfinite(logp).all()


class MatmulDtypes(TorchDispatchMode):
    """Records the dtype of every matrix product dispatched (the update's layers: baddbmm, addmm, mm)."""

    OPS = ("baddbmm", "addmm", "mm", "bmm")

    def __init__(self):
        super().__init__()
        self.seen: list[torch.dtype] = []

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        if func.__name__.split(".")[0] in self.OPS:
            self.seen.append(args[1].dtype)
        return func(*args, **(kwargs or {}))


@pytest.mark.parametrize("dtype", ["float32", "bfloat16"])
def test_bfloat16_runs_every_hidden_matmul_of_the_update_in_bfloat16(dtype):
    """matmul_dtype=bfloat16 is a speed option, so its losses only match float32 to ~3 digits and a loss
    test cannot tell whether a pass silently stayed float32. Count the products instead: 3 critic passes
    (target, Q, frozen) and 2 actor passes, each with 2 hidden layers in ``dtype`` and a float32 output."""
    cfg = AgentConfig(hidden=[16, 16], matmul_dtype=dtype)
    sac = make_sac(cfg)
    b = batch(8)
    torch.manual_seed(0)
    with MatmulDtypes() as mode:
        sac.losses(*(b[k] for k in BATCH_KEYS))
    want = getattr(torch, dtype)
    hidden = sum(d == want for d in mode.seen) if dtype != "float32" else len(mode.seen) - 5
    assert len(mode.seen) == 15 and hidden == 10, mode.seen
    assert sum(d == torch.float32 for d in mode.seen) == (15 if dtype == "float32" else 5)


def test_only_the_frozen_critic_pass_keeps_relu_outputs():
    """output_grad_relu changes only the actor loss's pass through frozen critic weights: the critic's
    trainable pass keeps the in-place relu anywhere in its graph (not just next to the output)."""
    obs, act = batch(4)["observation"], batch(4)["action"]
    critic = make_sac(AgentConfig(hidden=[16, 16])).critic
    for flag in (False, True):
        critic.output_grad_relu = flag
        assert not any("ReLUOutputGrad" in n for n in grad_fn_names(critic(obs, act)))
    frozen = critic(obs, act.requires_grad_(), [p.detach() for p in critic.params()])
    assert any("ReLUOutputGrad" in n for n in grad_fn_names(frozen))


# ---------------------------------------------------------------------------------------------- exploration


class ConstantActor(nn.Module):
    def __init__(self, action: torch.Tensor):
        super().__init__()
        self.action = action

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.action.expand(*obs.shape[:-1], self.action.shape[-1]).clone()


def test_random_exploration_probability_follows_the_paper_schedule():
    """p = 1 during warm-up, then random_prob * exp(-(frames - warmup) / decay); a decay of 0 switches the
    random actions off right after warm-up."""
    cfg = AgentConfig(warmup_frames=100, random_prob=0.3, random_decay_frames=50)
    policy = DecayingRandomPolicy(TensorDictModule(ConstantActor(SPEC.space.low), ["observation"], ["action"]),
                                  SPEC.space.low, SPEC.space.high, cfg)
    for frames, p in ((0, 1.0), (99, 1.0), (100, 0.3), (150, 0.3 * math.exp(-1)), (200, 0.3 * math.exp(-2))):
        policy.set_frames(frames)
        assert float(policy.p) == pytest.approx(p, rel=1e-6), frames
    policy.cfg = AgentConfig(warmup_frames=100, random_prob=0.3, random_decay_frames=0)
    policy.set_frames(101)
    assert float(policy.p) == 0.0


def test_random_exploration_replaces_whole_rows_by_uniform_actions():
    """Each row is either the actor's action or, with probability p, a uniform draw over the weight box."""
    low, high = SPEC.space.low, SPEC.space.high
    mid = (low + high) / 2
    cfg = AgentConfig(warmup_frames=0, random_prob=0.5, random_decay_frames=1e12)
    policy = DecayingRandomPolicy(TensorDictModule(ConstantActor(mid), ["observation"], ["action"]), low, high, cfg)
    assert policy.out_keys == ["action"] and policy.in_keys == ["observation"]

    def act(frames: int, n: int = 4000) -> torch.Tensor:
        policy.set_frames(frames)
        return policy(TensorDict({"observation": torch.zeros(n, OBS)}, batch_size=[n]))["action"]

    torch.manual_seed(0)
    a = act(0)  # p = 0.5
    kept = (a == mid).all(-1)
    assert ((a == mid).any(-1) == kept).all()  # whole rows, never single weights
    assert kept.float().mean().item() == pytest.approx(0.5, abs=0.03)
    rand = a[~kept]
    assert (rand >= low).all() and (rand <= high).all()
    torch.testing.assert_close(rand.mean(0), mid, rtol=0.05, atol=0.0)
    torch.testing.assert_close(rand.std(0), (high - low) / math.sqrt(12), rtol=0.05, atol=0.0)
    policy.cfg = AgentConfig(warmup_frames=10, random_prob=0.0)
    assert (act(5, 500) != mid).any(-1).all()  # warm-up: every row random
    assert (act(10, 500) == mid).all()  # p = 0: the actor alone


def test_random_exploration_draws_on_the_actions_device():
    """The uniform draws and the row picks are made on the device of the actions (a CUDA collector's):
    ``meta`` stands in for an accelerator, a CPU draw cannot mix with it."""
    low, high = torch.zeros(3, device="meta"), torch.ones(3, device="meta")
    actor = TensorDictModule(ConstantActor(torch.zeros(3, device="meta")), ["observation"], ["action"])
    policy = DecayingRandomPolicy(actor, low, high, AgentConfig(warmup_frames=10))
    policy.set_frames(0)
    td = policy(TensorDict({"observation": torch.zeros(4, OBS, device="meta")}, batch_size=[4], device="meta"))
    assert td["action"].device.type == "meta" and td["action"].shape == (4, 3)


# ---------------------------------------------------------------------------------------------- replay buffer


def test_buffer_samples_onto_the_requested_device(tmp_path: Path):
    buf = MemmapReplay(8, tmp_path / "b", undo_rows=0)
    buf.extend(rows(0, 4))
    s = buf.sample(5, device="meta")
    assert {v.device.type for v in s.values()} == {"meta"} and s["reward"].shape == (5,)


def test_buffer_keeps_only_the_latest_undo_file(tmp_path: Path):
    buf = MemmapReplay(6, tmp_path / "b", undo_rows=3)
    buf.extend(rows(0, 6))
    first = buf.save("6")["undo"]
    buf.extend(rows(6, 2))
    second = buf.save("8")["undo"]
    assert first == "undo_6.pt" and second == "undo_8.pt"
    buf.drop_old_undo(second)
    assert sorted(p.name for p in (tmp_path / "b").glob("undo_*.pt")) == ["undo_8.pt"]
    buf.drop_old_undo(None)
    assert list((tmp_path / "b").glob("undo_*.pt")) == []


def test_buffer_restores_into_a_new_nested_or_an_existing_folder(tmp_path: Path):
    buf = MemmapReplay(6, tmp_path / "src", undo_rows=3)
    buf.extend(rows(0, 8))
    meta = buf.save("8")
    for dest in (tmp_path / "run" / "checkpoints" / "buffer", tmp_path / "existing"):
        (tmp_path / "existing").mkdir(exist_ok=True)
        back = MemmapReplay(6, dest, undo_rows=3)
        back.restore(tmp_path / "src", meta)
        torch.testing.assert_close(back.data["reward"], buf.data["reward"])


def test_buffer_restore_names_a_missing_file_or_undo_file(tmp_path: Path):
    buf = MemmapReplay(6, tmp_path / "b", undo_rows=3)
    buf.extend(rows(0, 8))
    meta = buf.save("8")
    (tmp_path / "b" / meta["undo"]).unlink()
    with pytest.raises(ReplayBufferError, match=r"undo_8\.pt: undo rows of the checkpoint missing"):
        MemmapReplay(6, tmp_path / "b", undo_rows=3).restore(tmp_path / "b", meta)
    (tmp_path / "b" / "reward.bin").unlink()
    with pytest.raises(ReplayBufferError, match=r"reward\.bin: replay buffer file missing"):
        MemmapReplay(6, tmp_path / "b", undo_rows=3).restore(tmp_path / "b", meta)


def test_only_a_bfloat16_learner_warns_on_a_cpu_without_bfloat16_matmuls(monkeypatch):
    """The slow-bfloat16 warning belongs to the bfloat16 Learner: the existing test counts one warning
    over a bfloat16 and a float32 Learner together, which a float32-only warning would also give."""
    import warnings

    import sfw_rl.agent.sac as sac_module

    monkeypatch.setattr(sac_module, "cpu_has_fast_bfloat16", lambda: False)
    for dtype, n in (("float32", 0), ("bfloat16", 1)):
        cfg = AgentConfig(hidden=[8], matmul_dtype=dtype)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            Learner(make_sac(cfg), cfg)
        assert sum(issubclass(w.category, RuntimeWarning) for w in caught) == n, dtype
