"""``agent.algorithm`` -> the learning algorithm the trainer drives, and the bare actor ``policy_io`` loads.

Every algorithm offers the same face to ``sfw_rl.train``:

* ``actor``: a TensorDict module writing ``action`` (the five weights) from ``observation``; deterministic
  under ``ExplorationType.DETERMINISTIC`` (evaluation) and saved as ``best.pt``;
* ``policy``: what the collectors run (the actor plus its exploration);
* ``off_policy``: True -> the trainer fills the replay buffer and calls ``update(batch)`` (one gradient
  step on a sample of plain tensors, returning the losses named by ``loss_names``); False -> it calls
  ``learn(batch)`` on each collected batch and keeps no buffer;
* ``exploration`` (the random-action probability, logged), ``set_frames(frames)``, ``state_dict`` /
  ``load_state_dict`` (networks, targets and optimisers, for ``resume=``).
"""

from __future__ import annotations

from typing import Protocol

from tensordict.nn import TensorDictModuleBase
from torchrl.data import Bounded

from .config import AgentConfig
from .ppo import PPOAlgorithm
from .sac import SACAlgorithm, make_actor
from .td3 import TD3Algorithm, make_td3_actor


class Algorithm(Protocol):
    actor: TensorDictModuleBase
    policy: TensorDictModuleBase
    off_policy: bool
    loss_names: tuple[str, ...]

    @property
    def exploration(self) -> float: ...

    def set_frames(self, frames: int) -> None: ...

    def state_dict(self) -> dict: ...

    def load_state_dict(self, state: dict) -> None: ...


ALGORITHM_CLASSES = {"sac": SACAlgorithm, "td3": TD3Algorithm, "ppo": PPOAlgorithm}


def make_algorithm(cfg: AgentConfig, obs_size: int, action_spec: Bounded, device: str = "cpu") -> Algorithm:
    return ALGORITHM_CLASSES[cfg.algorithm](cfg, obs_size, action_spec, device)


def make_policy_actor(cfg: AgentConfig, obs_size: int, action_spec: Bounded) -> TensorDictModuleBase:
    """The bare actor of ``cfg.algorithm`` (no critics, no optimisers) whose ``state_dict`` is a
    checkpoint's ``actor``: SAC's and PPO's TanhNormal, or TD3's deterministic tanh actor."""
    if cfg.algorithm == "td3":
        return make_td3_actor(obs_size, action_spec, cfg)
    return make_actor(obs_size, action_spec, cfg)
