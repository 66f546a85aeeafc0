"""Export a checkpoint's deterministic SFW-SAC actor (normalisation included) to ONNX or TorchScript, with a
JSON sidecar describing its input and output, and nav2 parameter fragments for the static baselines.

The exported graph is: raw observation [B, N] (59 values, 62 with the motion features) ->
:func:`sfw_rl.envs.observation.normalise` (the env's own function, with the checkpoint's ranges) -> the
actor's MLP -> ``loc`` -> the TanhNormal's deterministic action ``(high + low) / 2 + (high - low) / 2 *
tanh(loc)``, which is what TorchRL's actor returns under ``ExplorationType.DETERMINISTIC`` (the action
evaluation uses).
"""

from __future__ import annotations

import json
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from sfw_rl.constants import DWA_WEIGHTS, SFW_WEIGHTS, STATIC_BEST_WEIGHTS
from sfw_rl.envs.config import WEIGHT_NAMES, EnvConfig, WeightsConfig
from sfw_rl.envs.observation import MotionScale, normalise, observation_size
from sfw_rl.planner.config import PlannerConfig
from sfw_rl.runs.checkpoint import CheckpointError, load_checkpoint, resolve_checkpoint
from sfw_rl.runs.policy_io import load_policy_and_config
from sfw_rl.sim.config import SimConfig

FORMATS = ("onnx", "torchscript")
CONTROLLER = "FollowPath"
PLUGIN = "social_force_window_planner::SFWPlannerNode"
# the SFW nav2 controller's parameter for each of the agent's weights (action order w_d, w_h, w_v, w_o, w_s)
NAV2_PARAMS = {"distance": "distance_weight", "heading": "angle_weight", "velocity": "vel_weight",
               "costmap": "costmap_weight", "social": "social_weight"}


@dataclass
class ExportConfig:
    """Schema of ``conf/export.yaml`` (``python -m sfw_rl.export``)."""

    checkpoint: str | None = None  # a training run folder, its checkpoints/ folder or a .pt file
    format: str = "onnx"  # onnx | torchscript
    out_dir: str | None = None  # default: the Hydra run folder
    opset: int = 17  # ONNX opset
    check: int = 1000  # random raw observations the export is checked on against the torch actor
    static_best: list[float] = field(default_factory=lambda: list(STATIC_BEST_WEIGHTS))  # sfw_rl/constants.py

    def validate(self) -> None:
        if not self.checkpoint:
            raise ValueError("checkpoint: give checkpoint=<training run folder, checkpoints/ folder or .pt file>")
        if self.format not in FORMATS:
            raise ValueError(f"format: expected one of {', '.join(FORMATS)}, got {self.format!r}")
        if self.check < 0:
            raise ValueError(f"check: must be >= 0, got {self.check}")
        if len(self.static_best) != 5 or any(w < 0 for w in self.static_best):
            raise ValueError(f"static_best: expected 5 weights >= 0, got {list(self.static_best)}")


@dataclass
class ObservationSpec:
    """What the observation's normalisation needs, from the checkpoint's training config."""

    low: list[float]
    high: list[float]
    initial: list[float]
    people: int
    people_range: float
    sectors: int
    lidar_range: float
    goal_scale: float
    agent_period: float
    planner_rate_hz: float
    motion: MotionScale | None = None  # the motion features' scales; None: the paper's 59 values

    @property
    def size(self) -> int:
        return observation_size(self.people, self.sectors, self.motion is not None)

    @classmethod
    def from_config(cls, cfg: dict) -> ObservationSpec:
        """Keys missing from the config take the schemas' defaults (what the run used)."""
        env, sim, weights, planner = EnvConfig(), SimConfig(), WeightsConfig(), PlannerConfig()

        def get(*keys: str, default: Any) -> Any:
            node: Any = cfg
            for k in keys:
                if not isinstance(node, dict) or k not in node:
                    return default
                node = node[k]
            return node

        return cls(low=list(get("weights", "low", default=weights.low)),
                   high=list(get("weights", "high", default=weights.high)),
                   initial=list(get("weights", "initial", default=weights.initial)),
                   people=int(get("env", "people_observed", default=env.people_observed)),
                   people_range=float(get("env", "people_range", default=env.people_range)),
                   sectors=int(get("sim", "lidar", "sectors", default=sim.lidar.sectors)),
                   lidar_range=float(get("sim", "lidar", "max_range", default=sim.lidar.max_range)),
                   goal_scale=float(get("env", "goal_distance_scale", default=env.goal_distance_scale)),
                   agent_period=float(get("env", "agent_period", default=env.agent_period)),
                   planner_rate_hz=float(get("planner", "rate_hz", default=planner.rate_hz)),
                   # a config without the key predates the motion features: its actor reads 59 values
                   motion=MotionScale(float(get("sim", "robot", "v_max", default=sim.robot.v_max)),
                                      float(get("sim", "robot", "w_max", default=sim.robot.w_max)),
                                      float(get("env", "stall_scale", default=env.stall_scale)))
                   if get("env", "observe_motion", default=False) else None)


def _loc_net(actor: nn.Module) -> nn.Module:
    """The actor's plain network (observation -> loc, scale): the TensorDictModule writing ``loc``."""
    for m in actor.modules():
        inner = getattr(m, "module", None)
        if ("loc" in list(getattr(m, "out_keys", ())) and isinstance(inner, nn.Module)
                and not isinstance(inner, nn.ModuleList)):
            return inner
    raise CheckpointError("actor: no module computing 'loc' found (not an SFW-SAC actor)")


class DeterministicActor(nn.Module):
    """Raw observation [B, N] -> weights [B, 5]: the env's normalisation, the actor's MLP, tanh squashing."""

    def __init__(self, net: nn.Module, spec: ObservationSpec):
        super().__init__()
        self.net = net
        self.register_buffer("low", torch.tensor(spec.low, dtype=torch.float32))
        self.register_buffer("high", torch.tensor(spec.high, dtype=torch.float32))
        self.people = spec.people
        self.people_range = spec.people_range
        self.lidar_range = spec.lidar_range
        self.goal_scale = spec.goal_scale
        self.motion = spec.motion
        # TorchRL's SafeTanhTransform keeps tanh this far inside (-1, 1)
        self.eps = float(torch.finfo(torch.float32).resolution)

    def forward(self, observation: Tensor) -> Tensor:
        x = normalise(observation, self.low, self.high, self.people, self.people_range, self.lidar_range,
                      self.goal_scale, self.motion)
        out = self.net(x)
        loc = out[0] if isinstance(out, tuple) else out[..., : self.low.shape[0]]
        t = torch.tanh(loc).clamp(-1.0 + self.eps, 1.0 - self.eps)
        return (self.high + self.low) / 2 + (self.high - self.low) / 2 * t


def observation_layout(spec: ObservationSpec) -> list[dict]:
    """Every input value in order, with its unit and meaning (the sidecar's ``observation``)."""
    rows = [
        {"name": "goal_angle", "unit": "rad",
         "meaning": "bearing of the goal in the robot frame, atan2(goal - position) - yaw, wrapped to [-pi, pi]"},
        {"name": "goal_distance", "unit": "m", "meaning": "straight-line distance to the goal"},
    ]
    for i, n in enumerate(WEIGHT_NAMES):
        rows.append({"name": f"previous_weight_{n}", "unit": "1",
                     "meaning": f"the {n} weight applied over the last agent step (at the start of an episode "
                                f"the initial {spec.initial[i]:g})"})
    for k in range(spec.people):
        what = f"the {k + 1}{['st', 'nd', 'rd'][k] if k < 3 else 'th'} closest person within " \
               f"{spec.people_range:g} m"
        rows += [
            {"name": f"person_{k}_angle", "unit": "rad", "meaning": f"bearing of {what}, robot frame (0 if none)"},
            {"name": f"person_{k}_distance", "unit": "m",
             "meaning": f"centre distance of {what} ({spec.people_range:g} if none)"},
            {"name": f"person_{k}_speed", "unit": "m/s", "meaning": f"speed of {what} (0 if none)"},
            {"name": f"person_{k}_orientation", "unit": "rad",
             "meaning": f"direction of motion of {what} relative to the robot's heading (0 if none or standing)"},
        ]
    width = 360.0 / spec.sectors
    for j in range(spec.sectors):
        lo = -180.0 + j * width
        rows.append({"name": f"lidar_sector_{j}", "unit": "m",
                     "meaning": f"closest LiDAR range between {lo:g} and {lo + width:g} deg (robot frame, "
                                f"counter-clockwise, 0 = ahead), saturated at {spec.lidar_range:g}"})
    if spec.motion is not None:
        rows += [
            {"name": "robot_speed", "unit": "m/s", "meaning": "the robot's forward speed v (odometry)"},
            {"name": "robot_turn_rate", "unit": "rad/s", "meaning": "the robot's turn rate w, counter-clockwise"},
            {"name": "robot_stalled_time", "unit": "s",
             "meaning": "time the robot has been slower than env.stall_speed, counted per planner cycle "
                        "(0 while moving)"},
        ]
    return [{"index": i} | r for i, r in enumerate(rows)]


def sidecar(spec: ObservationSpec, model_file: str, fmt: str, checkpoint: str, frames: int | None,
            algorithm: str = "sac") -> dict:
    return {
        "format": fmt,
        "model": model_file,
        "input": {"name": "observation", "dtype": "float32", "shape": [-1, spec.size],
                  "note": "raw values (units below); the model normalises them itself"},
        "output": {"name": "weights", "dtype": "float32", "shape": [-1, 5],
                   "note": "deterministic action, inside [low, high] of each weight"},
        "observation": observation_layout(spec),
        "weights": [{"index": i, "name": n, "param": f"{CONTROLLER}.{NAV2_PARAMS[n]}", "low": spec.low[i],
                     "high": spec.high[i], "initial": spec.initial[i]} for i, n in enumerate(WEIGHT_NAMES)],
        "agent_rate_hz": 1.0 / spec.agent_period,
        "planner_rate_hz": spec.planner_rate_hz,
        "controller": {"name": CONTROLLER, "plugin": PLUGIN},
        "normalisation": {"people_range": spec.people_range, "lidar_range": spec.lidar_range,
                          "goal_distance_scale": spec.goal_scale,
                          **({"motion": spec.motion._asdict()} if spec.motion is not None else {})},
        "source": {"checkpoint": checkpoint, "frames": frames, "algorithm": algorithm},
    }


def random_observations(spec: ObservationSpec, n: int, seed: int = 0) -> Tensor:
    """``n`` raw observations spread over each value's range (for the parity check)."""
    g = torch.Generator().manual_seed(seed)

    def u(lo, hi, *shape):
        return lo + (hi - lo) * torch.rand(n, *shape, generator=g)

    low, high = torch.tensor(spec.low), torch.tensor(spec.high)
    people = torch.stack((u(-math.pi, math.pi, spec.people), u(0.3, spec.people_range, spec.people),
                          u(0.0, 1.5, spec.people), u(-math.pi, math.pi, spec.people)), -1).reshape(n, -1)
    parts = [u(-math.pi, math.pi, 1), u(0.0, 1.5 * spec.goal_scale, 1), low + (high - low) * u(0, 1, 5),
             people, u(0.1, spec.lidar_range, spec.sectors)]
    if spec.motion is not None:
        m = spec.motion
        parts += [u(0.0, m.v_max, 1), u(-m.w_max, m.w_max, 1), u(0.0, 1.5 * m.stall_scale, 1)]
    return torch.cat(parts, -1)


def nav2_params(weights: list[float], comment: str) -> str:
    lines = [f"# {comment}", "controller_server:", "  ros__parameters:", f"    {CONTROLLER}:",
             f'      plugin: "{PLUGIN}"']
    lines += [f"      {NAV2_PARAMS[n]}: {float(w):g}" for n, w in zip(WEIGHT_NAMES, weights, strict=True)]
    return "\n".join(lines) + "\n"


def static_baselines(cfg: ExportConfig) -> dict[str, list[float]]:
    return {"sfw": list(SFW_WEIGHTS), "dwa": list(DWA_WEIGHTS), "static_best": list(cfg.static_best)}


def export(cfg: ExportConfig, out_dir: Path) -> dict:
    """Write the model, ``policy.json`` and ``nav2/<baseline>.yaml`` to ``out_dir``; returns a summary
    (files, the parity check's max abs difference)."""
    cfg.validate()
    actor, saved = load_policy_and_config(cfg.checkpoint)
    spec = ObservationSpec.from_config(saved)
    model = DeterministicActor(_loc_net(actor), spec).eval()
    if out_dir.exists() and not out_dir.is_dir():
        raise ValueError(f"out_dir: {out_dir} is a file, not a folder")
    out_dir.mkdir(parents=True, exist_ok=True)
    example = random_observations(spec, 4)
    if cfg.format == "onnx":
        try:
            import onnx  # noqa: F401
        except ImportError:
            raise ValueError("format=onnx needs onnx and onnxruntime: pip install -e '.[export]'") from None
        path = out_dir / "policy.onnx"
        with warnings.catch_warnings():  # the TorchScript-based exporter: no onnxscript needed for this MLP
            warnings.simplefilter("ignore")
            try:
                torch.onnx.export(model, (example,), str(path), input_names=["observation"],
                                  output_names=["weights"],
                                  dynamic_axes={"observation": {0: "batch"}, "weights": {0: "batch"}},
                                  opset_version=cfg.opset, dynamo=False)
            except RuntimeError as e:
                if "opset" not in str(e):
                    raise
                raise ValueError(f"opset: torch's ONNX exporter cannot write opset {cfg.opset} "
                                 f"({str(e).splitlines()[0]})") from None
    else:
        path = out_dir / "policy.pt"
        with torch.no_grad(), warnings.catch_warnings():  # torch.jit is deprecated but still the portable format
            warnings.simplefilter("ignore", DeprecationWarning)
            traced = torch.jit.trace(model, (example,))
        traced.save(str(path))
    frames = load_checkpoint(resolve_checkpoint(cfg.checkpoint))["_frames"]
    algorithm = str((saved.get("agent") or {}).get("algorithm", "sac"))
    meta = sidecar(spec, path.name, cfg.format, str(cfg.checkpoint), frames, algorithm)
    (out_dir / "policy.json").write_text(json.dumps(meta, indent=1) + "\n")
    nav2 = out_dir / "nav2"
    nav2.mkdir(exist_ok=True)
    for name, w in static_baselines(cfg).items():
        (nav2 / f"{name}.yaml").write_text(nav2_params(w, f"sfw_rl static baseline '{name}' as SFW controller "
                                                             "weights (nav2 params fragment)"))
    summary = {"model": str(path), "sidecar": str(out_dir / "policy.json"), "nav2": str(nav2)}
    other = out_dir / ("policy.pt" if cfg.format == "onnx" else "policy.onnx")
    if other.exists():  # an earlier export's model: kept (never delete a user's file), but no longer described
        summary["stale"] = (f"{other} is from an earlier export and does not match policy.json, which now "
                            f"describes {path.name}; delete it or export into a folder of its own")
    if cfg.check:
        summary["max_abs_diff"] = parity(actor, out_dir / "policy.json", spec, cfg.check)
    return summary



def torch_weights(actor: nn.Module, observations: Tensor, spec: ObservationSpec) -> Tensor:
    """The TorchRL actor's deterministic weights for raw observations, normalised as the env does."""
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    norm = normalise(observations, torch.tensor(spec.low), torch.tensor(spec.high), spec.people, spec.people_range,
                     spec.lidar_range, spec.goal_scale, spec.motion)
    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        td = actor(TensorDict({"observation": norm}, batch_size=[len(norm)]))
    return td.get("action")


def parity(actor: nn.Module, sidecar_path: Path, spec: ObservationSpec, n: int) -> float:
    """Max abs difference between the exported file (through :class:`WeightPolicy`) and the torch actor."""
    from .runtime import WeightPolicy

    obs = random_observations(spec, n, seed=1)
    want = torch_weights(actor, obs, spec).numpy()
    got = WeightPolicy(sidecar_path)(obs.numpy())
    return float(np.abs(got - want).max())
