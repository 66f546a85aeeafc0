"""Run an exported SFW-SAC policy without TorchRL: the raw observation in (62 values, or
59 for a policy trained with ``env.observe_motion=false``), the planner's 5 weights out.

    from sfw_rl.export import WeightPolicy
    policy = WeightPolicy("outputs/export/<run>/policy.json")      # the sidecar; the model file sits beside it
    weights = policy(observation)                 # numpy [N] -> [5] or [B, N] -> [B, 5], float32
    params = policy.params(weights)               # {"FollowPath.distance_weight": ..., ...} for nav2

The sidecar (``policy.json``) names the model file and its format (``onnx``: onnxruntime; ``torchscript``:
``torch.jit.load``), the observation layout (order, units, padding), the weights' nav2 parameter names and
ranges and the agent's rate. Only numpy plus onnxruntime or torch are imported, so this module runs on a
robot that has neither TorchRL nor this project's training stack.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np


class ExportError(ValueError):
    """An exported policy or its sidecar is missing or does not fit; one line naming the file."""


class WeightPolicy:
    """An exported deterministic actor: the RAW observation (metres, radians, the weights of the previous
    step; normalisation is inside the model) to the five SFW cost weights, clipped to their ranges."""

    def __init__(self, sidecar: str | Path):
        sidecar = Path(sidecar)
        if sidecar.is_dir():
            sidecar = sidecar / "policy.json"
        if not sidecar.is_file():
            raise ExportError(f"{sidecar}: no such policy sidecar")
        try:
            self.meta: dict[str, Any] = json.loads(sidecar.read_text())
            model = sidecar.parent / self.meta["model"]
            self.format = self.meta["format"]
            self.obs_size = int(self.meta["input"]["shape"][-1])
            self.param_names = [w["param"] for w in self.meta["weights"]]
            self.low = np.asarray([w["low"] for w in self.meta["weights"]], dtype=np.float32)
            self.high = np.asarray([w["high"] for w in self.meta["weights"]], dtype=np.float32)
        except (json.JSONDecodeError, KeyError, TypeError, IndexError) as e:
            raise ExportError(f"{sidecar}: not an sfw_rl policy sidecar ({type(e).__name__}: {e})") from None
        if not model.is_file():
            raise ExportError(f"{sidecar}: model: no such file {model}")
        self.agent_rate_hz = float(self.meta.get("agent_rate_hz", 2.0))
        if self.format == "onnx":
            try:
                import onnxruntime as ort
            except ImportError:
                raise ExportError(f"{sidecar}: format onnx needs onnxruntime (pip install onnxruntime, or the "
                                  "project's export extra)") from None
            opts = ort.SessionOptions()
            opts.intra_op_num_threads = 1
            self._session = ort.InferenceSession(str(model), opts, providers=["CPUExecutionProvider"])
            self._input = self._session.get_inputs()[0].name
            self._run = lambda x: self._session.run(None, {self._input: x})[0]
        elif self.format == "torchscript":
            import warnings

            import torch

            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)
                self._module = torch.jit.load(str(model), map_location="cpu").eval()

            def run(x: np.ndarray) -> np.ndarray:
                with torch.no_grad():
                    return self._module(torch.from_numpy(x)).numpy()

            self._run = run
        else:
            raise ExportError(f"{sidecar}: format: expected onnx or torchscript, got {self.format!r}")

    def __call__(self, observation: Any) -> np.ndarray:
        """Weights [5] for one observation [N], or [B, 5] for a batch [B, N] (N from the sidecar: 62 or 59)."""
        x = np.asarray(observation, dtype=np.float32)
        single = x.ndim == 1
        x = np.ascontiguousarray(x.reshape(1, -1) if single else x)
        if x.ndim != 2 or x.shape[1] != self.obs_size:
            raise ValueError(f"observation: expected shape [{self.obs_size}] or [B, {self.obs_size}], "
                             f"got {list(np.shape(observation))}")
        bad = ~np.isfinite(x)
        if bad.any():  # a NaN would pass the clip and reach the planner as a NaN weight
            row, col = (int(i) for i in np.argwhere(bad)[0])
            names = [o.get("name", "?") for o in self.meta.get("observation", [])]
            name = f" ({names[col]})" if col < len(names) else ""
            raise ValueError(f"observation: value {col}{name}{f' of row {row}' if not single else ''} is "
                             f"{x[row, col]}; every value must be finite (a missing person is distance 5, "
                             "a LiDAR sector without a return its range)")
        w = np.clip(self._run(x), self.low, self.high).astype(np.float32)
        return w[0] if single else w

    def params(self, weights: Any) -> dict[str, float]:
        """nav2 parameter name -> value for one weight vector (e.g. ``FollowPath.social_weight``)."""
        w = np.asarray(weights, dtype=np.float64).reshape(-1)
        return {name: float(v) for name, v in zip(self.param_names, w, strict=True)}
