"""PPO through TorchRL's own ``ClipPPOLoss`` and ``GAE``: on-policy, each collected batch learnt from
``agent.ppo.epochs`` times in minibatches, then dropped (no replay buffer).

The actor is SAC's (a TanhNormal between the weight bounds, ``sac.make_actor``) recording each action's
log-probability for the importance ratio, so evaluation, ``policy_io`` and the export treat a PPO actor
like a SAC one. It explores through its own Gaussian only: a uniformly random action would not be the
policy's, and PPO's ratio assumes it is. The critic is an MLP state value (TorchRL ``ValueOperator``).
As in TorchRL's sota PPO, the advantages (GAE, ``agent.ppo.gae_lambda``) are recomputed with the current
critic at the start of every epoch.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import MLP, ValueOperator
from torchrl.objectives import ClipPPOLoss, ValueEstimators

from .config import AgentConfig
from .sac import make_actor

LOSS_NAMES = ("loss_objective", "loss_critic", "loss_entropy", "entropy", "clip_fraction")


class PPOAlgorithm:
    """Clipped PPO on whole collected batches ``[rows, time]`` (:meth:`learn`)."""

    off_policy = False
    loss_names = LOSS_NAMES
    exploration = 0.0  # no uniformly random actions (see the module docstring)

    def __init__(self, cfg: AgentConfig, obs_size: int, action_spec: Bounded, device: str = "cpu"):
        self.cfg = cfg
        self.device = device
        self.actor = make_actor(obs_size, action_spec, cfg, return_log_prob=True).to(device)
        self.policy = self.actor
        value = MLP(in_features=obs_size, out_features=1, num_cells=list(cfg.hidden), activation_class=nn.ReLU)
        self.critic = ValueOperator(value, in_keys=["observation"]).to(device)
        p = cfg.ppo
        self.loss = ClipPPOLoss(self.actor, self.critic, clip_epsilon=p.clip_epsilon, entropy_bonus=p.entropy_coef > 0,
                                entropy_coeff=p.entropy_coef, critic_coeff=p.critic_coef, loss_critic_type="l2",
                                normalize_advantage=p.normalize_advantage)
        self.loss.make_value_estimator(ValueEstimators.GAE, gamma=cfg.gamma, lmbda=p.gae_lambda)
        self.actor_params = list(self.actor.parameters())
        self.critic_params = list(self.critic.parameters())
        kw = {"lr": cfg.lr, "fused": torch.device(device).type in ("cpu", "cuda")}
        self.optim = {"actor": torch.optim.Adam(self.actor_params, **kw),
                      "critic": torch.optim.Adam(self.critic_params, **kw)}
        self.updates = 0

    def set_frames(self, frames: int) -> None:
        """PPO's exploration does not follow a schedule."""

    def learn(self, batch: TensorDictBase) -> dict[str, float]:
        """``epochs`` passes of minibatch updates over one collected batch; the last minibatch's losses."""
        cfg, p = self.cfg, self.cfg.ppo
        batch = batch.to(self.device)
        n = batch.numel()
        out = None
        for _ in range(p.epochs):
            with torch.no_grad():
                self.loss.value_estimator(batch)  # advantage and value_target with the current critic
            flat = batch.reshape(-1)
            for idx in torch.randperm(n, device=flat.device).split(min(p.minibatch_size, n)):
                out = self.loss(flat[idx])
                total = out["loss_objective"] + out["loss_critic"]
                if "loss_entropy" in out.keys():
                    total = total + out["loss_entropy"]
                for opt in self.optim.values():
                    opt.zero_grad(set_to_none=True)
                total.backward()
                for params, norm in ((self.actor_params, cfg.actor_max_grad_norm),
                                     (self.critic_params, cfg.critic_max_grad_norm)):
                    if norm > 0:
                        torch.nn.utils.clip_grad_norm_(params, norm, foreach=True)
                for opt in self.optim.values():
                    opt.step()
                self.updates += 1
        assert out is not None
        return {k: float(out[k].detach().mean()) for k in LOSS_NAMES if k in out.keys()}

    def state_dict(self) -> dict:
        return {"actor": self.actor.state_dict(), "critic": self.critic.state_dict(),
                "optim": {k: o.state_dict() for k, o in self.optim.items()}, "updates": self.updates}

    def load_state_dict(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        for k, o in self.optim.items():
            o.load_state_dict(state["optim"][k])
        self.updates = int(state["updates"])
