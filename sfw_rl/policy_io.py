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


def load_policy(path: str | Path, device: str = "cpu") -> ProbabilisticActor:
    """The actor of a checkpoint (a run folder, its ``checkpoints/`` folder or a ``.pt`` file)."""
    p = Path(path)
    if p.is_dir() and (p / "checkpoints").is_dir():
        p = p / "checkpoints"
    state = load_checkpoint(p)
    try:
        cfg = yaml.safe_load(state["_config"]) or {}
        hidden = list(cfg["agent"]["hidden"])
        low, high = cfg["weights"]["low"], cfg["weights"]["high"]
        obs_size = 2 + 5 + 4 * int(cfg["env"]["people_observed"]) + int(cfg["sim"]["lidar"]["sectors"])
        spec = Bounded(low=torch.tensor(low, device=device), high=torch.tensor(high, device=device), shape=(5,),
                       device=device)
        actor = make_actor(obs_size, spec, SACConfig(hidden=hidden)).to(device)
        actor.load_state_dict(state["actor"])
    except (KeyError, TypeError, RuntimeError, yaml.YAMLError) as e:
        raise CheckpointError(f"{state.get('_path', p)}: checkpoint does not match the SFW-SAC actor "
                              f"({type(e).__name__}: {str(e).splitlines()[0][:120]})") from None
    return actor.eval()
