"""The tensor-only SAC update: same losses and gradients as TorchRL's SACLoss, per-network gradient
clipping, n-step transitions, the memory-mapped replay buffer's exact rollback."""

import io
import math

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded
from torchrl.data.postprocs import MultiStep
from torchrl.modules import MLP, ValueOperator
from torchrl.objectives import SACLoss

from sfw_rl.agent.config import AgentConfig
from sfw_rl.agent.replay import MemmapReplay
from sfw_rl.agent.sac import BATCH_KEYS, SAC, Learner, make_actor
from sfw_rl.train import to_transitions

OBS, ACT = 7, 5
SPEC = Bounded(low=torch.tensor([0.1, 0.1, 0.1, 0.5, 0.5]), high=torch.tensor([1.5, 1.0, 1.0, 3.0, 3.0]), shape=(5,))


def make_sac(cfg: AgentConfig) -> SAC:
    torch.manual_seed(3)
    return SAC(make_actor(OBS, SPEC, cfg), OBS, ACT, cfg)


def batch(n: int = 16, seed: int = 1) -> dict:
    g = torch.Generator().manual_seed(seed)
    return {"observation": torch.randn(n, OBS, generator=g), "action": SPEC.rand((n,)),
            "reward": torch.randn(n, generator=g), "next_observation": torch.randn(n, OBS, generator=g),
            "terminated": torch.rand(n, generator=g) < 0.3, "discount": torch.full((n,), 0.99)}


def torchrl_loss(sac: SAC, cfg: AgentConfig, loss_function: str = "l2") -> SACLoss:
    """TorchRL's SACLoss over the same actor, with the ensemble's weights copied into its vmapped critics."""
    net = MLP(in_features=OBS + ACT, out_features=1, num_cells=list(cfg.hidden), activation_class=torch.nn.ReLU)
    loss = SACLoss(actor_network=sac.actor, qvalue_network=ValueOperator(net, in_keys=["observation", "action"]),
                   num_qvalue_nets=2, loss_function=loss_function, alpha_init=cfg.alpha_init, delay_qvalue=True)
    loss.make_value_estimator(gamma=0.99)
    for params, critic in ((loss.qvalue_network_params, sac.critic), (loss.target_qvalue_network_params,
                                                                        sac.critic_target)):
        for i, (w, b) in enumerate(zip(critic.weights, critic.biases, strict=True)):
            params["module", str(2 * i), "weight"].data.copy_(w.detach().transpose(1, 2))
            params["module", str(2 * i), "bias"].data.copy_(b.detach().squeeze(1))
    return loss


@pytest.mark.parametrize("critic_loss", ["l2", "smooth_l1"])
def test_losses_and_gradients_equal_torchrl_sacloss(critic_loss):
    cfg = AgentConfig(hidden=[32, 32], critic_loss=critic_loss)
    sac = make_sac(cfg)
    loss = torchrl_loss(sac, cfg, critic_loss)
    b = batch()
    b["reward"] = b["reward"] * 3  # Huber's linear part (|error| > 1) is exercised too
    td = TensorDict({"observation": b["observation"], "action": b["action"],
                     "next": {"observation": b["next_observation"], "reward": b["reward"][:, None],
                              "done": b["terminated"][:, None], "terminated": b["terminated"][:, None]}},
                    batch_size=[16])
    torch.manual_seed(7)
    ref = loss(td)
    torch.manual_seed(7)
    actor_l, q_l, alpha_l, alpha, _ = sac.losses(*(b[k] for k in ("observation", "action", "reward",
                                                                  "next_observation", "terminated", "discount")))
    for ours, theirs in ((actor_l, "loss_actor"), (q_l, "loss_qvalue"), (alpha_l, "loss_alpha"), (alpha, "alpha")):
        torch.testing.assert_close(ours, ref[theirs], rtol=1e-5, atol=1e-5)
    # gradients: actor from the actor loss, critics from the critic loss (TorchRL weights are [out, in])
    g_ref = torch.autograd.grad(ref["loss_qvalue"], [loss.qvalue_network_params["module", "0", "weight"]])[0]
    g = torch.autograd.grad(q_l, [sac.critic.weights[0]])[0]
    torch.testing.assert_close(g.transpose(1, 2), g_ref, rtol=1e-4, atol=1e-5)
    first = sac.net[0][0].weight
    g_ref = torch.autograd.grad(ref["loss_actor"], [loss.actor_network_params["module", "0", "module", "0", "0",
                                                                              "weight"]])[0]
    g = torch.autograd.grad(actor_l, [first])[0]
    torch.testing.assert_close(g, g_ref, rtol=1e-4, atol=1e-5)


def test_log_prob_equals_tanh_normal():
    cfg = AgentConfig(hidden=[32, 32])
    sac = make_sac(cfg)
    obs = torch.randn(64, OBS)
    torch.manual_seed(5)
    action, logp = sac.sample(obs)
    loc, scale = sac.net(obs)
    torch.manual_seed(5)
    from torchrl.modules import TanhNormal

    dist = TanhNormal(loc, scale, low=SPEC.space.low, high=SPEC.space.high)
    ref_action, ref_logp = dist.rsample_and_log_prob()
    torch.testing.assert_close(action, ref_action)
    torch.testing.assert_close(logp, ref_logp, rtol=1e-5, atol=1e-4)
    assert (action >= SPEC.space.low).all() and (action <= SPEC.space.high).all()


def test_terminated_rows_do_not_bootstrap_and_discount_is_per_row():
    cfg = AgentConfig(hidden=[8])
    sac = make_sac(cfg)
    b = batch(4)
    b["reward"] = torch.tensor([1.0, 2.0, 3.0, 4.0])
    b["terminated"] = torch.tensor([True, False, False, True])
    b["discount"] = torch.tensor([0.9, 0.0, 0.5, 0.5])
    q = sac.critic(b["observation"], b["action"]).detach()  # [2, 4]
    torch.manual_seed(0)
    _, q_l, *_ = sac.losses(*(b[k] for k in ("observation", "action", "reward", "next_observation", "terminated",
                                             "discount")))
    # rows 0, 1, 3: target = reward (terminated, or discount 0); row 2: reward + 0.5 V(s')
    torch.manual_seed(0)
    with torch.no_grad():
        next_a, next_logp = sac.sample(b["next_observation"])
        v = sac.critic_target(b["next_observation"], next_a).min(0)[0] - math.exp(math.log(cfg.alpha_init)) * next_logp
    y = torch.tensor([1.0, 2.0, 3.0 + 0.5 * v[2].item(), 4.0])
    expected = ((q - y) ** 2).mean(-1).sum(0)
    torch.testing.assert_close(q_l.detach(), expected, rtol=1e-5, atol=1e-5)


def test_huber_bounds_the_critic_gradient_of_a_spike_and_reward_scale_scales_the_target():
    b = batch(8)
    b["reward"] = torch.zeros(8)
    b["reward"][0] = -400.0  # one collision in the batch
    grads = {}
    for loss in ("l2", "smooth_l1"):
        sac = make_sac(AgentConfig(hidden=[16], critic_loss=loss))
        torch.manual_seed(0)
        _, q_l, *_ = sac.losses(*(b[k] for k in ("observation", "action", "reward", "next_observation",
                                                 "terminated", "discount")))
        grads[loss] = torch.autograd.grad(q_l, [sac.critic.biases[-1]])[0].abs().max().item()
    # output bias = sum over the batch of d loss / d q: squared error ~ 2 * 400 / 8 from the spike alone;
    # Huber's per-row slope is at most 1 / 8, so at most 1 over the 8 rows
    assert grads["l2"] > 90 and grads["smooth_l1"] <= 1 + 1e-6
    # reward_scale c in the target = rewards multiplied by c in the batch
    scaled = make_sac(AgentConfig(hidden=[16], reward_scale=0.1))
    plain = make_sac(AgentConfig(hidden=[16]))
    b2 = dict(b, reward=b["reward"] * 0.1)
    torch.manual_seed(0)
    out_scaled = scaled.losses(*(b[k] for k in ("observation", "action", "reward", "next_observation",
                                                "terminated", "discount")))
    torch.manual_seed(0)
    out_plain = plain.losses(*(b2[k] for k in ("observation", "action", "reward", "next_observation",
                                               "terminated", "discount")))
    for x, y in zip(out_scaled, out_plain, strict=True):
        torch.testing.assert_close(x, y)


def test_bfloat16_matmuls_match_float32_losses_and_gradients():
    """agent.matmul_dtype=bfloat16: same losses and gradients as float32 to bfloat16's ~3 digits, master
    weights and outputs in float32, and one Learner step moves the same parameters the same way."""
    cfg32, cfg16 = AgentConfig(hidden=[64, 64]), AgentConfig(hidden=[64, 64], matmul_dtype="bfloat16")
    s32, s16 = make_sac(cfg32), make_sac(cfg16)
    b = batch(64)
    keys = ("observation", "action", "reward", "next_observation", "terminated", "discount")
    torch.manual_seed(0)
    out32 = s32.losses(*(b[k] for k in keys))
    torch.manual_seed(0)
    out16 = s16.losses(*(b[k] for k in keys))
    for x, y in zip(out16, out32, strict=True):
        assert x.dtype == torch.float32
        torch.testing.assert_close(x, y, rtol=2e-2, atol=2e-2)
    params32 = [s32.critic.weights[0], s32.net[0][0].weight]
    params16 = [s16.critic.weights[0], s16.net[0][0].weight]
    g32 = torch.autograd.grad(out32[1] + out32[0], params32)
    g16 = torch.autograd.grad(out16[1] + out16[0], params16)
    for x, y in zip(g16, g32, strict=True):
        assert x.dtype == torch.float32
        cos = torch.nn.functional.cosine_similarity(x.flatten(), y.flatten(), dim=0)
        assert cos > 0.99, cos
    assert all(p.dtype == torch.float32 for p in s16.parameters())
    l32, l16 = Learner(make_sac(cfg32), cfg32), Learner(make_sac(cfg16), cfg16)
    torch.manual_seed(1)
    l32.step(b)
    torch.manual_seed(1)
    l16.step(b)
    for x, y in zip(l16.sac.parameters(), l32.sac.parameters(), strict=True):
        torch.testing.assert_close(x, y, rtol=1e-2, atol=2e-3)


@pytest.mark.parametrize("fast", [True, False])
def test_bfloat16_on_a_cpu_without_bfloat16_matmuls_warns(monkeypatch, fast):
    """bfloat16 is a speed option: on a CPU that only emulates it (AVX2: ~15x slower than float32, README
    "Benchmarks") the Learner says so; float32 never warns."""
    import warnings

    import sfw_rl.agent.sac as sac_module

    monkeypatch.setattr(sac_module, "cpu_has_fast_bfloat16", lambda: fast)
    cfg16 = AgentConfig(hidden=[8], matmul_dtype="bfloat16")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        Learner(make_sac(cfg16), cfg16)
        Learner(make_sac(AgentConfig(hidden=[8])), AgentConfig(hidden=[8]))
    messages = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    if fast:
        assert messages == []
    else:
        assert len(messages) == 1 and messages[0].startswith("agent.matmul_dtype=bfloat16: this CPU (")
        assert "no bfloat16 matmul instructions" in messages[0]


@pytest.mark.parametrize("bad", [{"critic_loss": "l1"}, {"reward_scale": 0.0}, {"matmul_dtype": "float16"},
                                 {"algorithm": "td3", "critic_loss": "smooth_l1"}])
def test_critic_loss_and_reward_scale_are_validated(bad):
    with pytest.raises(ValueError, match="agent.critic_loss|agent.reward_scale|agent.matmul_dtype"):
        AgentConfig(**bad).validate()


def grad_norms(params) -> float:
    return torch.linalg.vector_norm(torch.stack([p.grad.norm() for p in params])).item()


def test_each_network_clipped_to_its_own_norm():
    b = batch(32)
    free = Learner(make_sac(AgentConfig(hidden=[32, 32], actor_max_grad_norm=0, critic_max_grad_norm=0)),
                   AgentConfig(hidden=[32, 32], actor_max_grad_norm=0, critic_max_grad_norm=0))
    torch.manual_seed(0)
    free.step(b)
    actor_norm, critic_norm = grad_norms(free.actor_params), grad_norms(free.critic_params)
    assert critic_norm > 1e-2 and actor_norm > 1e-3
    cfg = AgentConfig(hidden=[32, 32], actor_max_grad_norm=0, critic_max_grad_norm=critic_norm / 10)
    clipped = Learner(make_sac(cfg), cfg)
    torch.manual_seed(0)
    clipped.step(b)
    # the critic's gradient is scaled to its own limit; the actor's is untouched by the critic's size
    assert grad_norms(clipped.critic_params) == pytest.approx(critic_norm / 10, rel=1e-4)
    assert grad_norms(clipped.actor_params) == pytest.approx(actor_norm, rel=1e-5)
    cfg = AgentConfig(hidden=[32, 32], actor_max_grad_norm=actor_norm / 4, critic_max_grad_norm=0)
    clipped = Learner(make_sac(cfg), cfg)
    torch.manual_seed(0)
    clipped.step(b)
    assert grad_norms(clipped.actor_params) == pytest.approx(actor_norm / 4, rel=1e-4)
    assert grad_norms(clipped.critic_params) == pytest.approx(critic_norm, rel=1e-5)


def test_target_follows_with_tau_and_alpha_learns():
    cfg = AgentConfig(hidden=[16], tau=0.25)
    sac = make_sac(cfg)
    learner = Learner(sac, cfg)
    before = [p.detach().clone() for p in sac.critic_target.parameters()]
    log_alpha = sac.log_alpha.item()
    learner.step(batch())
    for t, old, new in zip(sac.critic_target.parameters(), before, sac.critic.parameters(), strict=True):
        torch.testing.assert_close(t, old + 0.25 * (new.detach() - old))
    assert sac.log_alpha.item() != log_alpha
    fixed = AgentConfig(hidden=[16], fixed_alpha=True)
    sac = make_sac(fixed)
    Learner(sac, fixed).step(batch())
    assert sac.log_alpha.item() == pytest.approx(math.log(0.2)) and "alpha" not in Learner(sac, fixed).optim


def test_output_grad_relu_gives_the_same_gradients():
    """The ReLU that keeps its output for the backward (what a compiled CPU update uses in the actor
    loss's frozen critic pass) gives bit-identical losses and gradients to ``relu_`` in eager mode, and
    only a pass through frozen weights uses it."""
    cfg = AgentConfig(hidden=[16, 16])
    grads, b = [], batch(8)
    for flag in (False, True):
        sac = make_sac(cfg)
        sac.critic.output_grad_relu = flag
        torch.manual_seed(0)
        out = sac.losses(*(b[k] for k in BATCH_KEYS))
        (out[0] + out[1] + out[2]).backward()
        grads.append([out[0].detach(), out[1].detach()] + [p.grad for p in sac.parameters() if p.grad is not None])
    assert len(grads[0]) == len(grads[1]) > 2
    for a, b in zip(*grads, strict=True):
        assert torch.equal(a, b)
    obs, act = batch(4)["observation"], batch(4)["action"]
    critic = make_sac(cfg).critic
    critic.output_grad_relu = True
    q = critic(obs, act)  # trainable weights: the in-place relu (its backward needs no output)
    assert "ReLUOutputGrad" not in str(q.grad_fn.next_functions)
    frozen = critic(obs, act.requires_grad_(), [p.detach() for p in critic.params()])
    node, names = frozen.grad_fn, set()
    while node is not None:
        names.add(type(node).__name__)
        node = next((n for n, _ in node.next_functions if n is not None), None)
    assert any("ReLUOutputGrad" in n for n in names), names


@pytest.mark.parametrize("dtype", ["float32", "bfloat16"])
def test_compiled_update_equals_eager(dtype):
    """``agent.compile`` follows the eager update over three steps, in float32 and with
    ``agent.matmul_dtype=bfloat16`` (the fastest update on a CPU with bfloat16 matmuls, README "Benchmarks";
    measured within 1e-6: the graph rounds to bfloat16 where the eager ops do)."""
    cfg = AgentConfig(hidden=[16, 16], matmul_dtype=dtype)
    eager = Learner(make_sac(cfg), cfg)
    compiled = Learner(make_sac(cfg), AgentConfig(hidden=[16, 16], matmul_dtype=dtype, compile=True))
    assert compiled.sac.critic.output_grad_relu and not eager.sac.critic.output_grad_relu
    for i in range(3):
        b = batch(8, seed=i)
        torch.manual_seed(i)
        out_e = eager.step(b)
        torch.manual_seed(i)
        out_c = compiled.step(b)
        torch.testing.assert_close(out_c, out_e, rtol=1e-4, atol=1e-5)
    for a, c in zip(eager.sac.parameters(), compiled.sac.parameters(), strict=True):
        torch.testing.assert_close(a, c, rtol=1e-4, atol=1e-5)


def test_compiled_update_skips_its_guards_only_for_a_batch_it_has_run_on():
    """From its second call on a batch layout the compiled step runs without dynamo's guard checks; a batch
    of another size must still be checked (and compiled for), not run through the graph of the last one."""
    cfg = AgentConfig(hidden=[16, 16])
    eager = Learner(make_sac(cfg), cfg)
    compiled = Learner(make_sac(cfg), AgentConfig(hidden=[16, 16], compile=True))
    for i, n in enumerate((8, 8, 12, 12, 8)):
        b = batch(n, seed=i)
        torch.manual_seed(i)
        out_e = eager.step(b)
        torch.manual_seed(i)
        out_c = compiled.step(b)
        torch.testing.assert_close(out_c, out_e, rtol=1e-4, atol=1e-5)
        assert compiled._warm[0][0] == (n, OBS)  # the layout it now skips the guards for
    for a, c in zip(eager.sac.parameters(), compiled.sac.parameters(), strict=True):
        torch.testing.assert_close(a, c, rtol=1e-4, atol=1e-5)


def grad_fn_names(t: torch.Tensor) -> set[str]:
    """The autograd node types of ``t``'s whole graph."""
    seen, todo, names = set(), [t.grad_fn], set()
    while todo:
        node = todo.pop()
        if node is None or node in seen:
            continue
        seen.add(node)
        names.add(type(node).__name__)
        todo += [n for n, _ in node.next_functions]
    return names


def test_bfloat16_output_grad_relu_covers_every_hidden_relu_with_the_same_numbers():
    """Under bfloat16 a compiled CPU update keeps every hidden ReLU's output (the actor's and every critic
    pass's), not only the frozen pass's: same losses and gradients, bit for bit, as the in-place relu."""
    cfg = AgentConfig(hidden=[16, 16], matmul_dtype="bfloat16")
    results, b = [], batch(8)
    for flag in (False, True):
        sac = make_sac(cfg)
        sac.critic.output_grad_relu = flag
        obs, act = b["observation"], b["action"]
        trainable = sac.critic(obs, act, sac.critic.params(torch.bfloat16))
        loc, _ = sac.actor_params(obs)
        assert ("ReLUOutputGradBackward" in grad_fn_names(trainable)) == flag
        assert ("ReLUOutputGradBackward" in grad_fn_names(loc)) == flag
        with torch.no_grad():  # no gradient, nothing to keep: the in-place relu
            assert sac.critic(obs, act, sac.critic.params(torch.bfloat16)).grad_fn is None
        torch.manual_seed(0)
        out = sac.losses(*(b[k] for k in BATCH_KEYS))
        (out[0] + out[1] + out[2]).backward()
        results.append([o.detach() for o in out] + [p.grad for p in sac.parameters() if p.grad is not None])
    assert len(results[0]) == len(results[1]) > 5
    for x, y in zip(*results, strict=True):
        assert torch.equal(x, y)


def test_compiled_and_eager_updates_resume_each_others_checkpoints():
    """The compiled step keeps its Adam state in the ``torch.optim.Adam`` objects, in their format: a
    checkpoint of either path resumes in the other and both continue alike, and a compiled learner that
    has already stepped reads the loaded state, not the state it compiled against."""
    cfg, ccfg = AgentConfig(hidden=[16, 16]), AgentConfig(hidden=[16, 16], compile=True)
    for src_cfg, dst_cfg in ((ccfg, cfg), (cfg, ccfg)):
        src, dst, twin = Learner(make_sac(src_cfg), src_cfg), Learner(make_sac(dst_cfg), dst_cfg), None
        torch.manual_seed(5)
        dst.step(batch(8, seed=9))  # dst has stepped (and, compiled, compiled) before it loads
        for i in range(2):
            torch.manual_seed(i)
            src.step(batch(8, seed=i))
        saved = io.BytesIO()  # through a file, as a checkpoint goes (a state_dict shares its tensors)
        torch.save({"sac": src.sac.state_dict(), "optim": src.state_dict()}, saved)
        saved.seek(0)
        sac_state, optim_state = torch.load(saved).values()
        assert {k: len(v["state"]) for k, v in optim_state.items()} == {"actor": 6, "qvalue": 6, "alpha": 1}
        assert float(optim_state["qvalue"]["state"][0]["step"]) == 2
        dst.sac.load_state_dict(sac_state)
        dst.load_state_dict(optim_state)
        for learner in (src, dst):
            torch.manual_seed(7)
            out = learner.step(batch(8, seed=3))
            twin = out if twin is None else twin
        torch.testing.assert_close(out, twin, rtol=1e-4, atol=1e-5)
        for a, b in zip(src.sac.parameters(), dst.sac.parameters(), strict=True):
            torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-5)
        assert float(dst.state_dict()["actor"]["state"][0]["step"]) == 3


# ---------------------------------------------------------------------------------------------- n-step


def collected(rewards, terminated, truncated=None) -> TensorDict:
    """One env row of T steps, observation = step index, next observation = index + 1."""
    T = len(rewards)
    term = torch.tensor(terminated)[None, :, None]
    trunc = torch.zeros_like(term) if truncated is None else torch.tensor(truncated)[None, :, None]
    obs = torch.arange(T, dtype=torch.float32)[None, :, None]
    return TensorDict({"observation": obs, "action": torch.zeros(1, T, ACT),
                       "next": {"observation": obs + 1, "reward": torch.tensor(rewards)[None, :, None],
                                "done": term | trunc, "terminated": term, "truncated": trunc}},
                      batch_size=[1, T])


def test_one_step_transitions_are_the_collected_ones():
    td = collected([1.0, 2.0, 3.0], [False, True, False])
    t = to_transitions(td, 0.9, None)
    torch.testing.assert_close(t["reward"], torch.tensor([1.0, 2.0, 3.0]))
    torch.testing.assert_close(t["discount"], torch.full((3,), 0.9))
    assert t["terminated"].tolist() == [False, True, False]
    assert t["next_observation"].squeeze(-1).tolist() == [1.0, 2.0, 3.0]


def test_n_step_returns_stop_at_episode_ends():
    # episode 1: steps 0-2, terminated at 2; episode 2: steps 3-5, cut by the time limit at 5; then 6
    td = collected([1.0, 2.0, 4.0, 1.0, 1.0, 1.0, 5.0], [False, False, True, False, False, False, False],
                   [False, False, False, False, False, True, False])
    g = 0.5
    t = to_transitions(td, g, MultiStep(g, 3))
    # step 0: r0 + g r1 + g^2 r2, bootstraps from step 2's next obs (terminal: no bootstrap)
    assert t["reward"].tolist() == pytest.approx([1 + g * 2 + g * g * 4, 2 + g * 4, 4, 1 + g + g * g, 1 + g, 1, 5])
    assert t["next_observation"].squeeze(-1).tolist() == [3, 3, 3, 6, 6, 6, 7]
    assert t["terminated"].tolist() == [True, True, True, False, False, False, False]
    assert t["discount"].tolist() == pytest.approx([g**3, g**2, g, g**3, g**2, g, g])


# ---------------------------------------------------------------------------------------------- buffer


def rows(start: int, n: int) -> dict:
    v = torch.arange(start, start + n, dtype=torch.float32)
    return {"observation": v[:, None].repeat(1, 3), "reward": v, "terminated": (v % 2 == 0)}


def test_buffer_rolls_back_to_its_checkpoint_after_the_ring_wrapped(tmp_path):
    buf = MemmapReplay(10, tmp_path / "buffer", undo_rows=6)
    buf.extend(rows(0, 8))
    buf.extend(rows(8, 4))  # wrapped: slots 0, 1 now hold 10, 11
    meta = buf.save("12")
    snapshot = {k: v.clone() for k, v in buf.data.items()}
    buf.extend(rows(12, 5))  # the run goes on after the checkpoint, then dies: slots 2-6 overwritten
    buf.drop_old_undo("undo_12.pt")
    del buf
    back = MemmapReplay(10, tmp_path / "buffer", undo_rows=6)
    back.restore(tmp_path / "buffer", meta)
    assert (len(back), back.cursor) == (10, 2)
    for k, v in snapshot.items():
        torch.testing.assert_close(back.data[k], v)
    # from another run's folder: the files are copied, the source stays untouched
    other = MemmapReplay(10, tmp_path / "other", undo_rows=6)
    other.restore(tmp_path / "buffer", meta)
    other.extend(rows(100, 3))
    torch.testing.assert_close(back.data["reward"], snapshot["reward"])


def test_buffer_before_wrapping_needs_no_undo_and_samples_only_filled_rows(tmp_path):
    buf = MemmapReplay(100, tmp_path / "b", undo_rows=10)
    buf.extend(rows(0, 20))
    meta = buf.save("20")
    assert meta["undo"] is None and meta["len"] == 20
    buf.extend(rows(20, 10))
    back = MemmapReplay(100, tmp_path / "b", undo_rows=10)
    back.restore(tmp_path / "b", meta)
    torch.manual_seed(0)
    s = back.sample(500)
    assert s["reward"].max() < 20 and s["observation"].shape == (500, 3)
    assert s["terminated"].dtype == torch.bool
