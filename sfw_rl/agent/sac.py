"""SAC actor, twin critics and loss built from TorchRL parts, plus the paper's decaying random exploration."""

from __future__ import annotations

import math

import torch
from tensordict import TensorDictBase
from tensordict.nn import NormalParamExtractor, TensorDictModule, TensorDictModuleBase
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import MLP, ProbabilisticActor, TanhNormal, ValueOperator
from torchrl.objectives import SACLoss, SoftUpdate

from .config import SACConfig


def make_actor(obs_size: int, action_spec: Bounded, cfg: SACConfig) -> ProbabilisticActor:
    """Gaussian actor squashed into the weight ranges (TanhNormal between the spec's bounds)."""
    n_act = action_spec.shape[-1]
    net = nn.Sequential(MLP(in_features=obs_size, out_features=2 * n_act, num_cells=list(cfg.hidden),
                            activation_class=nn.ReLU), NormalParamExtractor(scale_lb=1e-4))
    module = TensorDictModule(net, in_keys=["observation"], out_keys=["loc", "scale"])
    low, high = action_spec.space.low, action_spec.space.high
    while low.dim() > 1:
        low, high = low[0], high[0]
    return ProbabilisticActor(
        module=module,
        in_keys=["loc", "scale"],
        spec=Bounded(low=low, high=high, shape=(n_act,), device=low.device),
        distribution_class=TanhNormal,
        distribution_kwargs={"low": low, "high": high},
        return_log_prob=False,
        default_interaction_type="random",
    )


def make_qvalue(obs_size: int, n_act: int, cfg: SACConfig) -> ValueOperator:
    net = MLP(in_features=obs_size + n_act, out_features=1, num_cells=list(cfg.hidden), activation_class=nn.ReLU)
    return ValueOperator(module=net, in_keys=["observation", "action"])


def make_loss(actor: ProbabilisticActor, qvalue: ValueOperator, cfg: SACConfig) -> tuple[SACLoss, SoftUpdate]:
    loss = SACLoss(actor_network=actor, qvalue_network=qvalue, num_qvalue_nets=2, loss_function="l2",
                   alpha_init=cfg.alpha_init, fixed_alpha=cfg.fixed_alpha, delay_qvalue=True)
    loss.make_value_estimator(gamma=cfg.gamma)
    return loss, SoftUpdate(loss, tau=cfg.tau)


class DecayingRandomPolicy(TensorDictModuleBase):
    """Wraps the actor: each row takes a uniformly random action with probability ``p``.

    ``p`` is 1 during warm-up and then ``random_prob * exp(-frames / random_decay_frames)`` (the paper's
    exponentially decaying random exploration). It is a buffer, so weight syncing to collector workers
    carries it along. Draws use torch's global generator, seeded once by the training app.
    """

    def __init__(self, actor: ProbabilisticActor, low: torch.Tensor, high: torch.Tensor, cfg: SACConfig):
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
