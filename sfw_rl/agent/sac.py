"""SAC actor, twin critics and the learner's update step, plus the paper's decaying random exploration.

The actor is a TorchRL ``ProbabilisticActor`` (TanhNormal between the weight bounds): collectors,
evaluation and ``policy_io`` use it as a TensorDict module. The update is a tensor-only function over
plain tensors, so no TensorDict work sits in the hot path and ``torch.compile`` sees one graph:

* the twin critic is one :class:`EnsembleCritic` (stacked weights, batched matmuls), as TorchRL's
  ``SACLoss`` vmaps its ensemble;
* :meth:`SAC.losses` is TorchRL ``SACLoss`` v2 written out (same target, same sum-over-critics MSE,
  same actor and alpha losses, ``rsample_and_log_prob`` of the TanhNormal at the exact pre-tanh value);
  ``tests/test_sac_update.py`` checks it against ``SACLoss`` on the same parameters and noise;
* :class:`Learner` owns the optimisers (one Adam per network), clips each network's gradient on its
  own, soft-updates the target critic with one ``_foreach_lerp_`` and, with ``agent.compile``, compiles
  that whole step (gradients, clipping, Adam, target) into one graph the way TorchRL's sota SAC compiles
  its ``update()``; on CUDA it can also capture the compiled step in a CUDA graph (``agent.cudagraphs``).
"""

from __future__ import annotations

import math
import warnings

import torch
import torch._inductor.config
from tensordict import TensorDictBase
from tensordict.nn import NormalParamExtractor, TensorDictModule, TensorDictModuleBase
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal

from sfw_rl.compiling import compile_fn

from .config import AgentConfig

LOG_2 = math.log(2.0)
HALF_LOG_2PI = 0.5 * math.log(2 * math.pi)


def spec_bounds(action_spec: Bounded) -> tuple[torch.Tensor, torch.Tensor]:
    """The per-weight bounds [n_act] of a (possibly batched) action spec."""
    low, high = action_spec.space.low, action_spec.space.high
    while low.dim() > 1:
        low, high = low[0], high[0]
    return low, high


# the pre-tanh std's floor: biased_softplus (TorchRL's default scale map) is already >= 0.01, so scale_lb names
# that floor (a lower one would never act)
_SCALE_FLOOR = 0.01


def make_actor(obs_size: int, action_spec: Bounded, cfg: AgentConfig, return_log_prob: bool = False
               ) -> ProbabilisticActor:
    """Gaussian actor squashed into the weight ranges (TanhNormal between the spec's bounds); PPO's
    collectors also record each action's log-probability (``return_log_prob``)."""
    n_act = action_spec.shape[-1]
    net = nn.Sequential(MLP(in_features=obs_size, out_features=2 * n_act, num_cells=list(cfg.hidden),
                            activation_class=nn.ReLU), NormalParamExtractor(scale_lb=_SCALE_FLOOR))
    module = TensorDictModule(net, in_keys=["observation"], out_keys=["loc", "scale"])
    low, high = spec_bounds(action_spec)
    return ProbabilisticActor(
        module=module,
        in_keys=["loc", "scale"],
        spec=Bounded(low=low, high=high, shape=(n_act,), device=low.device),
        distribution_class=TanhNormal,
        distribution_kwargs={"low": low, "high": high},
        return_log_prob=return_log_prob,
        default_interaction_type="random",
    )


def actor_net(actor: ProbabilisticActor) -> nn.Module:
    """The actor's plain ``nn.Module``: observation -> (loc, scale)."""
    return actor.module[0].module


@torch.library.custom_op("sfw_rl::relu_backward", mutates_args=())
def relu_backward(grad: torch.Tensor, out: torch.Tensor) -> torch.Tensor:
    """ReLU's gradient from its output, as eager autograd computes it (``threshold_backward``), as an op
    the compiler cannot look into (see :class:`ReLUOutputGrad`)."""
    return torch.ops.aten.threshold_backward(grad, out, 0.0)


@relu_backward.register_fake
def _relu_backward_shape(grad: torch.Tensor, out: torch.Tensor) -> torch.Tensor:
    return torch.empty_like(grad)


class ReLUOutputGrad(torch.autograd.Function):
    """ReLU that keeps its (floating-point) output for the backward instead of letting a compiled graph keep
    a boolean mask. Where only input gradients flow (the actor loss's pass through frozen critic weights)
    inductor otherwise saves ``out <= 0`` as bools, and its AVX2 CPU kernels convert float masks to and
    from bools element by element: 1.9 ms per [2, 256, 256] mask stored, against 0.06 ms for the eager
    backward (AMD EPYC Zen 2, one thread), which made the compiled update slower than eager at batch 256.
    Under ``agent.matmul_dtype=bfloat16`` it does so for every hidden ReLU (a float32 mask of a bfloat16
    activation): 0.9 ms for one [256, 256] mask kernel on a Zen 5, ~2 ms an update in all, which had made
    the compiled bfloat16 update slower than the eager one. Same numbers as ``relu`` (same forward, same
    backward op)."""

    @staticmethod
    def forward(x: torch.Tensor) -> torch.Tensor:
        return x.relu()

    @staticmethod
    def setup_context(ctx, inputs, output) -> None:
        ctx.save_for_backward(output)

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> torch.Tensor:
        (out,) = ctx.saved_tensors
        return relu_backward(grad, out)


class EnsembleCritic(nn.Module):
    """``n`` Q networks (MLP over [observation, action], ReLU) as stacked weights: one batched matmul
    per layer for the whole ensemble. Each member is initialised like ``nn.Linear``.

    ``output_grad_relu`` (set by a :class:`Learner` that compiles on a CPU): the ReLUs whose compiled
    backward would otherwise read a boolean mask use :class:`ReLUOutputGrad`: in float32 those of a pass
    through frozen weights that needs gradients (a trainable pass saves its ReLU outputs as the next
    layer's inputs anyway), under a lower ``dtype`` every hidden ReLU a gradient flows through."""

    output_grad_relu: bool = False

    def __init__(self, in_features: int, hidden: list[int], n: int = 2):
        super().__init__()
        sizes = [in_features, *hidden, 1]
        self.n = n
        self.weights = nn.ParameterList()
        self.biases = nn.ParameterList()
        for fan_in, fan_out in zip(sizes[:-1], sizes[1:], strict=True):
            bound = 1.0 / math.sqrt(fan_in)
            self.weights.append(nn.Parameter(torch.empty(n, fan_in, fan_out).uniform_(-bound, bound)))
            self.biases.append(nn.Parameter(torch.empty(n, 1, fan_out).uniform_(-bound, bound)))

    def params(self, dtype: torch.dtype = torch.float32) -> list[torch.Tensor]:
        """[w0, b0, w1, b1, ...]; with a lower ``dtype`` the hidden layers are cast to it (once per
        update, differentiably) and the output layer stays in the weights' float32."""
        params = [p for wb in zip(self.weights, self.biases, strict=True) for p in wb]
        if dtype == params[0].dtype:
            return params
        return [p.to(dtype) for p in params[:-2]] + params[-2:]

    def forward(self, obs: torch.Tensor, action: torch.Tensor, params: list[torch.Tensor] | None = None
                ) -> torch.Tensor:
        """Q values [n, B] of ``B`` (observation, action) pairs; ``params`` (see :meth:`params`) replaces
        the module's own (the detached critic of the actor loss, the bfloat16 hidden layers)."""
        if params is None:
            params = self.params()
        keep_output = self.output_grad_relu and torch.is_grad_enabled() and (
            params[0].dtype != torch.float32 or not any(p.requires_grad for p in params))
        h = torch.cat([obs, action], -1).to(params[0].dtype)
        h = h.expand(params[0].shape[0], *h.shape)  # every member sees the same batch: [n, B, in]
        for i in range(0, len(params), 2):
            if i + 2 == len(params):
                h = h.to(params[i].dtype)  # the Q value itself in float32
            h = torch.baddbmm(params[i + 1], h, params[i])
            if i + 2 < len(params):
                # in place: baddbmm's backward does not need its output (~10% of the update)
                h = ReLUOutputGrad.apply(h) if keep_output else h.relu_()
        return h.squeeze(-1)


def mlp_forward(layers: list[nn.Linear], obs: torch.Tensor, dtype: torch.dtype, keep_output: bool = False
                ) -> torch.Tensor:
    """A ReLU MLP's forward with the hidden layers' matmuls in ``dtype`` (weights cast differentiably,
    float32 kept as the master copy) and the output layer in float32; ``keep_output``: the ReLUs are
    :class:`ReLUOutputGrad` (a compiled CPU update, see :class:`EnsembleCritic`)."""
    h = obs.to(dtype)
    for lin in layers[:-1]:
        h = nn.functional.linear(h, lin.weight.to(dtype), lin.bias.to(dtype))
        h = ReLUOutputGrad.apply(h) if keep_output and torch.is_grad_enabled() else h.relu_()
    return nn.functional.linear(h.to(layers[-1].weight.dtype), layers[-1].weight, layers[-1].bias)


class SAC(nn.Module):
    """Actor, twin critic, target critic and temperature of one SAC agent.

    ``losses`` is SACLoss v2 (TorchRL) over plain tensors: target
    ``y = r + discount * (1 - terminated) * (min_i Q'_i(s', a') - alpha log pi(a'|s'))`` with
    ``a' ~ pi(s')``; ``loss_qvalue = sum_i mean((Q_i(s, a) - y)^2)``; ``loss_actor = mean(alpha log pi(a~|s)
    - min_i Q_i(s, a~))`` through detached critic weights; ``loss_alpha = -mean(log_alpha (log pi + H))``
    with target entropy ``H = -action_dim``. ``discount`` is gamma per row (gamma**n for n-step rows).
    ``agent.critic_loss: smooth_l1`` swaps the squared error for Huber with beta 1 (TorchRL's
    ``loss_function="smooth_l1"``); ``agent.reward_scale`` multiplies ``r`` in the target.
    ``agent.matmul_dtype: bfloat16`` runs the hidden layers' matmuls of every network in the update in
    bfloat16 (AMX / tensor cores; float32 master weights, inputs and Q / actor outputs): the update's
    matmuls are most of its time at batch 256 (README "Benchmarks").
    """

    def __init__(self, actor: ProbabilisticActor, obs_size: int, n_act: int, cfg: AgentConfig):
        super().__init__()
        self.actor = actor
        self.critic = EnsembleCritic(obs_size + n_act, list(cfg.hidden), 2)
        self.critic_target = EnsembleCritic(obs_size + n_act, list(cfg.hidden), 2)
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.critic_target.requires_grad_(False)
        log_alpha = torch.tensor(math.log(cfg.alpha_init))
        if cfg.fixed_alpha:
            self.register_buffer("log_alpha", log_alpha)
        else:
            self.log_alpha = nn.Parameter(log_alpha)
        spec = actor.spec["action"] if "action" in actor.spec.keys() else actor.spec
        low, high = spec.space.low, spec.space.high
        self.register_buffer("act_loc", (high + low) / 2)
        self.register_buffer("act_scale", (high - low) / 2)
        self.register_buffer("log_act_scale", torch.log((high - low) / 2).sum())
        self.register_buffer("target_entropy", torch.tensor(-float(n_act)))
        self.net = actor_net(actor)
        self.huber = cfg.critic_loss == "smooth_l1"
        self.dtype = getattr(torch, cfg.matmul_dtype)
        self.actor_layers = [m for m in self.net[0] if isinstance(m, nn.Linear)]
        self.reward_scale = float(cfg.reward_scale)

    def actor_params(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The actor's (loc, scale) as the update computes them (``agent.matmul_dtype``)."""
        if self.dtype == torch.float32:
            return self.net(obs)
        return self.net[1](mlp_forward(self.actor_layers, obs, self.dtype, self.critic.output_grad_relu))

    def sample(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Reparameterised action and its log-probability (TanhNormal scored at the pre-tanh value)."""
        loc, scale = self.actor_params(obs)
        z = loc + scale * torch.randn_like(loc)
        t = torch.tanh(z)
        eps = torch.finfo(t.dtype).resolution
        t = t.clamp(-1 + eps, 1 - eps)  # TorchRL's SafeTanhTransform bounds
        action = self.act_loc + self.act_scale * t
        normal = -((z - loc) ** 2) / (2 * scale**2) - scale.log() - HALF_LOG_2PI
        ladj = 2.0 * (LOG_2 - z - nn.functional.softplus(-2.0 * z))  # log |d tanh(z)/dz|
        log_prob = (normal - ladj).sum(-1) - self.log_act_scale
        return action, log_prob

    def forward(self, *batch: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """:meth:`losses` (what ``torch.func.functional_call`` runs in the compiled update)."""
        return self.losses(*batch)

    def losses(self, obs, action, reward, next_obs, terminated, discount) -> tuple[torch.Tensor, ...]:
        """(loss_actor, loss_qvalue, loss_alpha, alpha, entropy); reward, terminated, discount: [B]."""
        alpha = self.log_alpha.detach().exp()
        critic = self.critic.params(self.dtype)  # cast once, used by both critic passes
        with torch.no_grad():
            next_action, next_logp = self.sample(next_obs)
            next_q = (self.critic_target(next_obs, next_action, self.critic_target.params(self.dtype)).min(0)[0]
                      - alpha * next_logp)
            target = self.reward_scale * reward + discount * (~terminated).to(reward.dtype) * next_q
        q = self.critic(obs, action, critic)
        if self.huber:
            loss_qvalue = nn.functional.smooth_l1_loss(q, target.expand_as(q), reduction="none").mean(-1).sum(0)
        else:
            loss_qvalue = (q - target).pow(2).mean(-1).sum(0)
        new_action, logp = self.sample(obs)
        frozen = [p.detach() for p in critic]
        q_new = self.critic(obs, new_action, frozen).min(0)[0]
        loss_actor = (alpha * logp - q_new).mean()
        loss_alpha = -(self.log_alpha * (logp.detach() + self.target_entropy)).mean()
        return loss_actor, loss_qvalue, loss_alpha, alpha, -logp.detach().mean()


def cpu_has_fast_bfloat16() -> bool:
    """Whether this CPU multiplies bfloat16 matrices in hardware (AVX512-BF16 or AMX, as oneDNN reports):
    without them bfloat16 matmuls are emulated, 13-15x slower than float32 on an AVX2-only core (README
    "Benchmarks"). A torch without the probe counts as fast (no warning rather than a false one)."""
    try:
        return bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())
    except (AttributeError, RuntimeError):
        return True


def warn_slow_matmul_dtype(dtype: torch.dtype, device: str) -> None:
    """``agent.matmul_dtype=bfloat16`` is a speed option: say so when this CPU would make it a slowdown."""
    if dtype == torch.bfloat16 and torch.device(device).type == "cpu" and not cpu_has_fast_bfloat16():
        warnings.warn(f"agent.matmul_dtype=bfloat16: this CPU ({torch.backends.cpu.get_cpu_capability()}) has no "
                      "bfloat16 matmul instructions, so the update runs emulated bfloat16, far slower than "
                      "agent.matmul_dtype=float32", RuntimeWarning, stacklevel=3)


BATCH_KEYS = ("observation", "action", "reward", "next_observation", "terminated", "discount")


class Learner:
    """SAC's optimisers and one gradient step over a batch of plain tensors (see :data:`BATCH_KEYS`).

    One Adam per network (actor, critic, temperature); each network's gradient is clipped to its own
    norm (``agent.actor_max_grad_norm``, ``agent.critic_max_grad_norm``; 0 = no clipping); the target
    critic follows with ``tau``.

    With ``agent.compile`` the whole step is one inductor graph (compiled at the first step, ~10-40 s on a
    CPU), as TorchRL's sota SAC compiles its ``update()``: the gradients come from ``torch.func.grad``
    over :meth:`SAC.forward` and the clipping, the three Adam steps and the target's lerp are traced with
    them, so no autograd engine, optimiser ``step()`` or per-op dispatch runs between the kernels. Those
    had been ~1-1.5 ms of a ~5-7 ms update at batch 256 on one CPU thread (README "Benchmarks"); from its
    second call on a batch layout it also runs without dynamo's guard checks (:meth:`_compiled_call`). The
    Adam state lives in the ``torch.optim.Adam`` objects all the same (created in the same format,
    updated in place), so checkpoints load into either path.
    """

    def __init__(self, sac: SAC, cfg: AgentConfig, device: str = "cpu"):
        self.sac = sac
        self.cfg = cfg
        warn_slow_matmul_dtype(sac.dtype, device)
        fused = torch.device(device).type in ("cpu", "cuda")
        kw = {"lr": cfg.lr, "fused": fused}
        self.actor_params = list(sac.net.parameters())
        self.critic_params = list(sac.critic.parameters())
        self.target_params = list(sac.critic_target.parameters())
        self.optim = {"actor": torch.optim.Adam(self.actor_params, **kw),
                      "qvalue": torch.optim.Adam(self.critic_params, **kw)}
        self.max_norm = {"actor": cfg.actor_max_grad_norm, "qvalue": cfg.critic_max_grad_norm, "alpha": 0.0}
        if isinstance(sac.log_alpha, nn.Parameter):
            self.optim["alpha"] = torch.optim.Adam([sac.log_alpha], **kw)
        sac.critic.output_grad_relu = cfg.compile and torch.device(device).type == "cpu"
        self._state: dict[str, tuple[list[torch.Tensor], ...]] | None = None  # built once, again after a load
        self._warm: tuple | None = None  # (shape, stride, dtype, device) of each batch tensor of the last call
        if cfg.compile:
            names = {p: n for n, p in sac.named_parameters()}
            self._names = {k: [names[p] for p in o.param_groups[0]["params"]] for k, o in self.optim.items()}
            # the compiled step draws its noise from torch's global generator like the eager one (same
            # numbers, and a checkpointed RNG state resumes it exactly)
            torch._inductor.config.fallback_random = True
            self._compiled = compile_fn(self._compiled_step, fullgraph=True, dynamic=False,
                                        mode="reduce-overhead" if cfg.cudagraphs else None)

    def step(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """One SAC update; returns the detached [loss_actor, loss_qvalue, loss_alpha, alpha, entropy]."""
        if self.cfg.compile:
            return self._compiled_call(tuple(batch[k] for k in BATCH_KEYS))
        out = self.sac.losses(*(batch[k] for k in BATCH_KEYS))
        for opt in self.optim.values():
            opt.zero_grad(set_to_none=True)
        (out[0] + out[1] + out[2]).backward()
        if self.cfg.actor_max_grad_norm > 0:
            torch.nn.utils.clip_grad_norm_(self.actor_params, self.cfg.actor_max_grad_norm, foreach=True)
        if self.cfg.critic_max_grad_norm > 0:
            torch.nn.utils.clip_grad_norm_(self.critic_params, self.cfg.critic_max_grad_norm, foreach=True)
        for opt in self.optim.values():
            opt.step()
        with torch.no_grad():
            torch._foreach_lerp_(self.target_params, self.critic_params, self.cfg.tau)
        return torch.stack([o.detach() for o in out])

    def _compiled_call(self, batch: tuple[torch.Tensor, ...]) -> torch.Tensor:
        """Run the compiled step, skipping dynamo's guard checks once it has run on a batch of the same
        layout. Those check every one of the step's ~130 input tensors (parameters, Adam moments, the batch)
        at every call: ~0.24 ms of a ~5 ms update at batch 256 on one CPU thread, and the step ran 1.12-1.13x
        as fast without them (docs/benchmark-log.md, 2026-12-25). Skipping is safe here because nothing the guards
        protect can change between two calls but the batch, which this compares itself: the networks and
        the Adam state are the same tensors (updated in place) until :meth:`load_state_dict`, which makes
        the next call check the guards again; the configs and flags the step reads are fixed at
        construction. A batch of another layout runs with the guards (compiling again if it must)."""
        args = (batch, self._adam_state())
        layout = tuple((t.shape, t.stride(), t.dtype, t.device) for t in batch)
        if layout == self._warm:
            with torch.compiler.set_stance("default", skip_guard_eval_unsafe=True):
                return self._compiled(*args)
        out = self._compiled(*args)
        self._warm = layout
        return out

    def _adam_state(self) -> dict[str, tuple[list[torch.Tensor], ...]]:
        """Per optimiser: (params, exp_avg, exp_avg_sq, step) lists, the state created as ``torch.optim.Adam``
        creates it where a parameter has none yet. Built at the first step and kept (the step updates these
        tensors in place); :meth:`load_state_dict` drops it, since a loaded checkpoint replaces them."""
        if self._state is not None:
            return self._state
        state = {}
        for key, opt in self.optim.items():
            params = opt.param_groups[0]["params"]
            for p in params:
                if not opt.state[p]:
                    opt.state[p] = {"step": torch.zeros((), dtype=torch.float32, device=p.device),
                                    "exp_avg": torch.zeros_like(p, memory_format=torch.preserve_format),
                                    "exp_avg_sq": torch.zeros_like(p, memory_format=torch.preserve_format)}
            state[key] = (params, *([opt.state[p][k] for p in params] for k in ("exp_avg", "exp_avg_sq", "step")))
        self._state = state
        return state

    def _loss_sum(self, params: dict[str, torch.Tensor], batch: tuple[torch.Tensor, ...]
                  ) -> tuple[torch.Tensor, torch.Tensor]:
        # tie_weights=False: the actor's weights are named once (``sac.net`` is a module inside ``sac.actor``),
        # and torch's tying pass over the two paths fails inside a compiled torch.func.grad
        out = torch.func.functional_call(self.sac, params, batch, tie_weights=False)
        return out[0] + out[1] + out[2], torch.stack([o.detach() for o in out])

    def _compiled_step(self, batch: tuple[torch.Tensor, ...], state: dict[str, tuple[list[torch.Tensor], ...]]
                       ) -> torch.Tensor:
        """:meth:`step`'s eager path as one traceable function: the same gradients (each network's own
        loss reaches only it, through the detached critic of the actor loss), the same clipping as
        ``clip_grad_norm_``, the same Adam arithmetic as ``torch.optim.Adam`` (no weight decay, no amsgrad),
        in place on the parameters and the optimisers' state."""
        params = {n: p.detach() for key, (ps, *_) in state.items() for n, p in zip(self._names[key], ps, strict=True)}
        grads, out = torch.func.grad(self._loss_sum, has_aux=True)(params, batch)
        with torch.no_grad():
            for key, (ps, exp_avg, exp_avg_sq, steps) in state.items():
                gs = [grads[n] for n in self._names[key]]
                if self.max_norm[key] > 0:
                    coef = (self.max_norm[key] / (torch.nn.utils.get_total_norm(gs) + 1e-6)).clamp(max=1.0)
                    gs = [g * coef for g in gs]
                group = self.optim[key].param_groups[0]
                # Adam's arithmetic written out: torch.optim.adam.adam traces too (capturable=True), but the
                # compiled step ran ~7% slower with it (docs/benchmark-log.md, 2026-12-25)
                lr, (beta1, beta2), eps = group["lr"], group["betas"], group["eps"]
                for p, g, m, v, t in zip(ps, gs, exp_avg, exp_avg_sq, steps, strict=True):
                    t.add_(1)
                    m.lerp_(g, 1 - beta1)
                    v.mul_(beta2).addcmul_(g, g, value=1 - beta2)
                    denom = v.sqrt() / (1 - beta2**t).sqrt() + eps
                    p.sub_(m / denom * (lr / (1 - beta1**t)))
            torch._foreach_lerp_(self.target_params, self.critic_params, self.cfg.tau)
        return out

    def state_dict(self) -> dict:
        return {k: o.state_dict() for k, o in self.optim.items()}

    def load_state_dict(self, state: dict) -> None:
        if set(state) != set(self.optim):
            raise KeyError(f"optimisers {sorted(state)} in the checkpoint, {sorted(self.optim)} here")
        for k, o in self.optim.items():
            o.load_state_dict(state[k])
        self._state = self._warm = None  # new Adam state tensors: rebuild the lists, check the guards again


LOSS_NAMES = ("loss_actor", "loss_qvalue", "loss_alpha", "alpha", "entropy")


class DecayingRandomPolicy(TensorDictModuleBase):
    """Wraps the actor: each row takes a uniformly random action with probability ``p``.

    ``p`` is 1 during warm-up and then ``random_prob * exp(-frames / random_decay_frames)`` (the paper's
    exponentially decaying random exploration). It is a buffer, so weight syncing to collector workers
    carries it along. Draws use torch's global generator, seeded once by the training app.
    """

    def __init__(self, actor: TensorDictModuleBase, low: torch.Tensor, high: torch.Tensor, cfg: AgentConfig):
        super().__init__()
        self.actor = actor
        self.cfg = cfg
        self.register_buffer("low", low.clone())
        self.register_buffer("high", high.clone())
        self.register_buffer("p", torch.ones(()))
        self.in_keys = list(actor.in_keys)
        self.out_keys = ["action"]

    def set_frames(self, frames: int) -> None:
        cfg = self.cfg
        if frames < cfg.warmup_frames:
            p = 1.0
        else:
            p = cfg.random_prob * math.exp(-(frames - cfg.warmup_frames) / max(cfg.random_decay_frames, 1e-9))
        self.p.fill_(p)

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        td = self.actor(td)
        if float(self.p) <= 0:
            return td
        action = td.get("action")
        u = torch.rand(action.shape, device=action.device)
        rand_action = self.low + (self.high - self.low) * u
        pick = torch.rand(action.shape[:-1], device=action.device) < self.p
        td.set("action", torch.where(pick.unsqueeze(-1), rand_action, action))
        return td


class SACAlgorithm:
    """SAC as the trainer drives every algorithm (``sfw_rl.agent.algorithms``): the actor, the collectors'
    policy (with the decaying random exploration), one update per replay batch, and the training state."""

    off_policy = True
    loss_names = LOSS_NAMES

    def __init__(self, cfg: AgentConfig, obs_size: int, action_spec: Bounded, device: str = "cpu"):
        self.actor = make_actor(obs_size, action_spec, cfg)
        self.sac = SAC(self.actor, obs_size, action_spec.shape[-1], cfg).to(device)
        self.learner = Learner(self.sac, cfg, device)
        low, high = spec_bounds(action_spec)
        self.policy = DecayingRandomPolicy(self.actor, low, high, cfg)

    @property
    def exploration(self) -> float:
        return float(self.policy.p)

    def set_frames(self, frames: int) -> None:
        self.policy.set_frames(frames)

    def update(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.learner.step(batch)

    def state_dict(self) -> dict:
        return {"sac": self.sac.state_dict(), "optim": self.learner.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.sac.load_state_dict(state["sac"])
        self.learner.load_state_dict(state["optim"])
