"""TD3 through TorchRL's own ``TD3Loss``: a deterministic actor, twin critics, target-policy smoothing and
delayed actor updates (Fujimoto et al. 2018), on the same replay buffer and collectors as SAC.

TD3 acts in the unit box: the actor's MLP gives ``loc``, ``tanh`` maps it into [-1, 1]^5 (``action_unit``)
and an affine map onto the weight ranges gives the env's ``action``. The critics and ``TD3Loss`` work on
``action_unit``, so the smoothing and exploration noises are in half-ranges of each weight (the weights'
ranges differ by a factor of five: an absolute noise would swamp the narrow ones). The deterministic
action is ``(high + low) / 2 + (high - low) / 2 * tanh(loc)``, the same map as SAC's mean action, so the
export (``sfw_rl.export``) and ``policy_io`` read a TD3 actor like a SAC one.
"""

from __future__ import annotations

import math

import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.data import Bounded
from torchrl.modules import MLP, AdditiveGaussianModule, TanhModule, ValueOperator
from torchrl.objectives import SoftUpdate, TD3Loss, ValueEstimators

from .config import AgentConfig
from .sac import DecayingRandomPolicy, spec_bounds

LOSS_NAMES = ("loss_actor", "loss_qvalue")


class UnitToBounds(nn.Module):
    """[-1, 1] -> [low, high], per weight (a module, so collector workers, which receive it pickled, can rebuild it)."""

    def __init__(self, low: torch.Tensor, high: torch.Tensor):
        super().__init__()
        self.register_buffer("mid", (high + low) / 2)
        self.register_buffer("span", (high - low) / 2)

    def forward(self, unit: torch.Tensor) -> torch.Tensor:
        return self.mid + self.span * unit


def _unit_spec(n_act: int, device) -> Bounded:
    return Bounded(low=-torch.ones(n_act, device=device), high=torch.ones(n_act, device=device), shape=(n_act,),
                   device=device)


def make_td3_actor(obs_size: int, action_spec: Bounded, cfg: AgentConfig) -> TensorDictSequential:
    """observation -> loc -> action_unit (tanh) -> action (the weights), deterministic."""
    low, high = spec_bounds(action_spec)
    n_act = low.shape[-1]
    net = MLP(in_features=obs_size, out_features=n_act, num_cells=list(cfg.hidden), activation_class=nn.ReLU)
    return TensorDictSequential(
        TensorDictModule(net, in_keys=["observation"], out_keys=["loc"]),
        TanhModule(in_keys=["loc"], out_keys=["action_unit"], low=-torch.ones(n_act), high=torch.ones(n_act),
                   clamp=True),
        TensorDictModule(UnitToBounds(low, high), in_keys=["action_unit"], out_keys=["action"]))


class TD3Algorithm:
    """TD3 on replay batches of plain tensors (:data:`sfw_rl.agent.sac.BATCH_KEYS`).

    Each :meth:`update` takes one critic step; every ``agent.td3.policy_delay``-th also takes an actor step
    and moves the target actor and critics by ``tau`` (TorchRL ``SoftUpdate``). n-step rows reach
    ``TD3Loss``'s TD(0) target as ``steps_to_next_obs`` (gamma is raised to it), recovered from the stored
    ``discount = gamma ** steps``.
    """

    off_policy = True
    loss_names = LOSS_NAMES

    def __init__(self, cfg: AgentConfig, obs_size: int, action_spec: Bounded, device: str = "cpu"):
        self.cfg = cfg
        low, high = spec_bounds(action_spec)
        n_act = low.shape[-1]
        self.actor = make_td3_actor(obs_size, action_spec, cfg).to(device)
        # the collectors' policy: the same modules with Gaussian noise between tanh and the affine map, active
        # only under ExplorationType.RANDOM (what collectors use), so evaluation stays deterministic
        sigma = cfg.td3.exploration_noise
        noise = [AdditiveGaussianModule(_unit_spec(n_act, device), sigma_init=sigma, sigma_end=sigma,
                                        action_key="action_unit", safe=True)] if sigma > 0 else []
        noisy = TensorDictSequential(self.actor[0], self.actor[1], *noise, self.actor[2])
        self.policy = DecayingRandomPolicy(noisy, low, high, cfg).to(device)
        critic = MLP(in_features=obs_size + n_act, out_features=1, num_cells=list(cfg.hidden),
                     activation_class=nn.ReLU)
        self.qvalue = ValueOperator(critic, in_keys=["observation", "action_unit"],
                                    out_keys=["state_action_value"]).to(device)
        self.loss = TD3Loss(actor_network=self.actor, qvalue_network=self.qvalue, action_spec=_unit_spec(n_act, device),
                            num_qvalue_nets=2, policy_noise=cfg.td3.policy_noise, noise_clip=cfg.td3.noise_clip,
                            delay_actor=True, delay_qvalue=True)
        self.loss.set_keys(action="action_unit")
        self.loss.make_value_estimator(ValueEstimators.TD0, gamma=cfg.gamma)
        self.target = SoftUpdate(self.loss, tau=cfg.tau)
        self.to_unit = self.actor[-1].module
        self.actor_params = list(self.loss.actor_network_params.flatten_keys().values())
        self.critic_params = list(self.loss.qvalue_network_params.flatten_keys().values())
        kw = {"lr": cfg.lr, "fused": torch.device(device).type in ("cpu", "cuda")}
        self.optim = {"actor": torch.optim.Adam(self.actor_params, **kw),
                      "qvalue": torch.optim.Adam(self.critic_params, **kw)}
        self.log_gamma = math.log(cfg.gamma) if cfg.gamma < 1 else None
        self.steps = 0
        self.last_actor_loss = torch.zeros((), device=device)

    @property
    def exploration(self) -> float:
        """The probability of a uniformly random action (logged as train/random_prob)."""
        return float(self.policy.p)

    def set_frames(self, frames: int) -> None:
        self.policy.set_frames(frames)

    def as_tensordict(self, batch: dict[str, torch.Tensor]) -> TensorDict:
        """A replay batch in ``TD3Loss``'s keys: the action in the unit box, n-step rows' step counts."""
        n = batch["reward"].shape[0]
        unit = (batch["action"] - self.to_unit.mid) / self.to_unit.span
        if self.log_gamma is None:
            steps = torch.ones(n, 1, device=unit.device)
        else:
            steps = (batch["discount"].log() / self.log_gamma).round().unsqueeze(-1)
        term = batch["terminated"].unsqueeze(-1)
        return TensorDict({"observation": batch["observation"], "action_unit": unit, "steps_to_next_obs": steps,
                           "next": {"observation": batch["next_observation"], "reward": batch["reward"].unsqueeze(-1),
                                    "done": term, "terminated": term}}, batch_size=[n])

    def _step(self, name: str, loss: torch.Tensor, params: list[torch.Tensor], max_norm: float) -> None:
        opt = self.optim[name]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        if max_norm > 0:
            torch.nn.utils.clip_grad_norm_(params, max_norm, foreach=True)
        opt.step()

    def update(self, batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """One TD3 update; the detached [loss_actor (of the last actor step), loss_qvalue]."""
        td = self.as_tensordict(batch)
        loss_q, _ = self.loss.value_loss(td)
        self._step("qvalue", loss_q, self.critic_params, self.cfg.critic_max_grad_norm)
        self.steps += 1
        if self.steps % self.cfg.td3.policy_delay == 0:
            loss_a, _ = self.loss.actor_loss(td)
            self._step("actor", loss_a, self.actor_params, self.cfg.actor_max_grad_norm)
            self.target.step()
            self.last_actor_loss = loss_a.detach()
        return torch.stack([self.last_actor_loss, loss_q.detach()])

    def state_dict(self) -> dict:
        return {"loss": self.loss.state_dict(), "optim": {k: o.state_dict() for k, o in self.optim.items()},
                "steps": self.steps}

    def load_state_dict(self, state: dict) -> None:
        self.loss.load_state_dict(state["loss"])
        for k, o in self.optim.items():
            o.load_state_dict(state["optim"][k])
        self.steps = int(state["steps"])
