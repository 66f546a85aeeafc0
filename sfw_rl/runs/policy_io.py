"""Load a trained actor (sac, td3 or ppo) from a checkpoint for evaluation (no training state needed)."""

from __future__ import annotations

from pathlib import Path

import torch
import yaml
from tensordict.nn import TensorDictModuleBase
from torchrl.data import Bounded

from sfw_rl.agent.algorithms import make_policy_actor
from sfw_rl.agent.config import ALGORITHMS, AgentConfig
from sfw_rl.envs.observation import observation_size
from sfw_rl.runs.checkpoint import CheckpointError, load_checkpoint, resolve_checkpoint

# the env settings an actor's observation depends on: an evaluation must build its env with the values the
# policy was trained with, whatever its own config says (envs/observation.py)
OBSERVATION_ENV_KEYS = ("people_observed", "people_range", "goal_distance_scale", "observe_motion", "stall_speed",
                        "stall_scale", "agent_period")


def load_policy(path: str | Path, device: str = "cpu") -> TensorDictModuleBase:
    """The actor of a checkpoint (a run folder, its ``checkpoints/`` folder or a ``.pt`` file)."""
    return load_policy_and_config(path, device)[0]


def load_policy_and_config(path: str | Path, device: str = "cpu") -> tuple[TensorDictModuleBase, dict]:
    """The actor of a checkpoint and the training config it was saved with (a plain dict)."""
    p = resolve_checkpoint(path)
    state = load_checkpoint(p)
    try:
        cfg = yaml.safe_load(state["_config"]) or {}
        hidden = list(cfg["agent"]["hidden"])
        low, high = cfg["weights"]["low"], cfg["weights"]["high"]
        # a config without observe_motion predates the motion features: 59 values
        obs_size = observation_size(int(cfg["env"]["people_observed"]), int(cfg["sim"]["lidar"]["sectors"]),
                                    bool(cfg["env"].get("observe_motion", False)))
        spec = Bounded(low=torch.tensor(low, device=device), high=torch.tensor(high, device=device), shape=(5,),
                       device=device)
        # a config without agent.algorithm predates td3 / ppo: sac
        algorithm = str(cfg["agent"].get("algorithm", "sac"))
        if algorithm not in ALGORITHMS:
            raise KeyError(f"agent.algorithm {algorithm!r} is none of {', '.join(ALGORITHMS)}")
        actor = make_policy_actor(AgentConfig(algorithm=algorithm, hidden=hidden), obs_size, spec).to(device)
        actor.load_state_dict(state["actor"])
    except (KeyError, TypeError, RuntimeError, yaml.YAMLError) as e:
        raise CheckpointError(f"{state.get('_path', p)}: checkpoint does not match the actor its config names "
                              f"({type(e).__name__}: {str(e).splitlines()[0][:120]})") from None
    return actor.eval(), cfg
