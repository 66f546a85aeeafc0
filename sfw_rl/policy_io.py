"""Load a trained SFW-SAC actor from a checkpoint for evaluation (no training state needed)."""

from __future__ import annotations

from pathlib import Path

import torch
import yaml
from torchrl.data import Bounded
from torchrl.modules import ProbabilisticActor

from sfw_rl.agent.config import SACConfig
from sfw_rl.agent.sac import make_actor
from sfw_rl.checkpoint import CheckpointError, load_checkpoint
from sfw_rl.envs.observation import observation_size

# the env settings an actor's observation depends on: an evaluation must build its env with the values the
# policy was trained with, whatever its own config says (envs/observation.py)
OBSERVATION_ENV_KEYS = ("people_observed", "people_range", "goal_distance_scale", "observe_motion", "stall_speed",
                        "stall_scale", "agent_period")


def load_policy(path: str | Path, device: str = "cpu") -> ProbabilisticActor:
    """The actor of a checkpoint (a run folder, its ``checkpoints/`` folder or a ``.pt`` file)."""
    return load_policy_and_config(path, device)[0]


def load_policy_and_config(path: str | Path, device: str = "cpu") -> tuple[ProbabilisticActor, dict]:
    """The actor of a checkpoint and the training config it was saved with (a plain dict)."""
    p = Path(path)
    if p.is_dir() and (p / "checkpoints").is_dir():
        p = p / "checkpoints"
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
        actor = make_actor(obs_size, spec, SACConfig(hidden=hidden)).to(device)
        actor.load_state_dict(state["actor"])
    except (KeyError, TypeError, RuntimeError, yaml.YAMLError) as e:
        raise CheckpointError(f"{state.get('_path', p)}: checkpoint does not match the SFW-SAC actor "
                              f"({type(e).__name__}: {str(e).splitlines()[0][:120]})") from None
    return actor.eval(), cfg
