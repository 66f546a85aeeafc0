"""Policy export (``python -m sfw_rl.export``): ONNX / TorchScript parity with the torch actor on raw
observations, the sidecar, the TorchRL-free runtime, nav2 fragments and bad input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
import yaml
from torchrl.data import Bounded

from sfw_rl.agent.config import AgentConfig
from sfw_rl.agent.sac import make_actor
from sfw_rl.constants import STATIC_BEST_WEIGHTS
from sfw_rl.envs.config import WeightsConfig
from sfw_rl.export import ExportError, WeightPolicy
from sfw_rl.export.exporter import ExportConfig, ObservationSpec, export, random_observations, torch_weights
from sfw_rl.runs.checkpoint import save_checkpoint
from sfw_rl.runs.policy_io import load_policy

ROOT = Path(__file__).resolve().parents[1]
W = WeightsConfig()


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    """A training run folder holding a small random actor (no training)."""
    torch.manual_seed(0)
    spec = Bounded(low=torch.tensor(W.low), high=torch.tensor(W.high), shape=(5,))
    actor = make_actor(59, spec, AgentConfig(hidden=[32, 16]))
    with torch.no_grad():  # larger outputs, so that some weights saturate near their bounds too
        for p in actor.parameters():
            p.mul_(3.0)
    folder = tmp_path_factory.mktemp("run")
    config = {"agent": {"hidden": [32, 16]}, "weights": {"low": W.low, "high": W.high, "initial": W.initial},
              "env": {"people_observed": 4, "people_range": 5.0, "goal_distance_scale": 20.0, "agent_period": 0.5},
              "sim": {"lidar": {"sectors": 36, "max_range": 3.0}}, "planner": {"rate_hz": 10.0}}
    save_checkpoint(folder / "checkpoints", {"actor": actor.state_dict()}, yaml.safe_dump(config), frames=42)
    return folder


@pytest.mark.parametrize("fmt", ["onnx", "torchscript"])
def test_export_matches_the_torch_actor_on_raw_observations(run, tmp_path, fmt):
    summary = export(ExportConfig(checkpoint=str(run), format=fmt), tmp_path)
    assert summary["max_abs_diff"] < 1e-5
    policy = WeightPolicy(tmp_path / "policy.json")
    spec = ObservationSpec.from_config({})
    obs = random_observations(spec, 1000, seed=7)
    want = torch_weights(load_policy(run), obs, spec).numpy()
    got = policy(obs.numpy())
    assert got.shape == (1000, 5) and np.abs(got - want).max() < 1e-5
    assert policy(obs[0].numpy()).shape == (5,)
    assert ((got >= np.array(W.low) - 1e-6) & (got <= np.array(W.high) + 1e-6)).all()
    assert np.ptp(got, axis=0).min() > 0.05  # the observation matters: not a constant


def test_a_model_of_the_other_format_left_by_an_earlier_export_is_kept_and_named(run, tmp_path):
    """policy.json describes one model file; an older policy.onnx beside a new policy.pt would look current
    to a deployment that picks files by name, so the summary names it (and nothing is deleted)."""
    first = export(ExportConfig(checkpoint=str(run), format="onnx", check=0), tmp_path)
    assert "stale" not in first
    second = export(ExportConfig(checkpoint=str(run), format="torchscript", check=0), tmp_path)
    assert (tmp_path / "policy.onnx").exists() and (tmp_path / "policy.pt").exists()
    assert "policy.onnx" in second["stale"] and "policy.pt" in second["stale"]
    assert json.loads((tmp_path / "policy.json").read_text())["model"] == "policy.pt"


def test_sidecar_layout_and_nav2_fragments(run, tmp_path):
    export(ExportConfig(checkpoint=str(run), format="torchscript", check=0), tmp_path)
    meta = json.loads((tmp_path / "policy.json").read_text())
    obs = meta["observation"]
    assert len(obs) == 59 and [o["index"] for o in obs] == list(range(59))
    assert [o["name"] for o in obs[:2]] == ["goal_angle", "goal_distance"]
    assert obs[7]["name"] == "person_0_angle" and obs[8]["unit"] == "m" and obs[-1]["name"] == "lidar_sector_35"
    assert all(o["unit"] in ("rad", "m", "m/s", "1") for o in obs)
    assert [w["param"] for w in meta["weights"]] == ["FollowPath.distance_weight", "FollowPath.angle_weight",
                                                      "FollowPath.vel_weight", "FollowPath.costmap_weight",
                                                      "FollowPath.social_weight"]
    assert [w["low"] for w in meta["weights"]] == W.low and [w["high"] for w in meta["weights"]] == W.high
    assert meta["agent_rate_hz"] == 2.0 and meta["input"]["shape"] == [-1, 59]
    assert meta["source"]["frames"] == 42  # the checkpoint's frame count (it used to come out null)
    policy = WeightPolicy(tmp_path)
    assert list(policy.params([1, 2, 3, 4, 5])) == [w["param"] for w in meta["weights"]]
    bad = np.zeros((2, 59), dtype=np.float32)
    bad[1, 7] = np.nan  # a NaN would pass the clip to the ranges and reach the planner
    with pytest.raises(ValueError, match=rf"^observation: value 7 \({obs[7]['name']}\) of row 1 is nan; every "
                                         r"value must be finite"):
        policy(bad)
    with pytest.raises(ValueError, match=r"^observation: value 0 \(goal_angle\) is inf;"):
        policy(np.r_[np.inf, np.zeros(58)])
    expected = {"sfw": [1.0, 0.6, 0.8, 2.0, 2.0], "dwa": [1.0, 0.6, 0.8, 2.0, 0.0],
                "static_best": list(STATIC_BEST_WEIGHTS)}
    keys = ["distance_weight", "angle_weight", "vel_weight", "costmap_weight", "social_weight"]
    for name, weights in expected.items():
        params = yaml.safe_load((tmp_path / "nav2" / f"{name}.yaml").read_text())
        follow = params["controller_server"]["ros__parameters"]["FollowPath"]
        assert [follow[k] for k in keys] == weights, name
        assert follow["plugin"] == "social_force_window_planner::SFWPlannerNode"


def test_runtime_needs_no_torchrl(run, tmp_path):
    export(ExportConfig(checkpoint=str(run), format="onnx", check=0), tmp_path)
    code = ("import sys; from sfw_rl.export import WeightPolicy; import numpy as np; "
            f"w = WeightPolicy({str(tmp_path / 'policy.json')!r})(np.zeros(59, dtype=np.float32)); "
            "assert w.shape == (5,); assert 'torchrl' not in sys.modules and 'tensordict' not in sys.modules; "
            "print('ok')")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def test_bad_input(run, tmp_path):
    with pytest.raises(ValueError, match="^format: expected one of onnx, torchscript"):
        ExportConfig(checkpoint=str(run), format="tflite").validate()
    with pytest.raises(ValueError, match="^checkpoint: "):
        ExportConfig().validate()
    with pytest.raises(ExportError, match="no such policy sidecar"):
        WeightPolicy(tmp_path / "nothing.json")
    export(ExportConfig(checkpoint=str(run), format="torchscript", check=0), tmp_path)
    with pytest.raises(ValueError, match=r"^observation: expected shape \[59\]"):
        WeightPolicy(tmp_path)(np.zeros(58))
    (tmp_path / "policy.pt").unlink()
    with pytest.raises(ExportError, match="model: no such file"):
        WeightPolicy(tmp_path)
    (tmp_path / "a_file").write_text("kept")
    with pytest.raises(ValueError, match=rf"^out_dir: {tmp_path / 'a_file'} is a file, not a folder$"):
        export(ExportConfig(checkpoint=str(run), format="torchscript", check=0), tmp_path / "a_file")
    assert (tmp_path / "a_file").read_text() == "kept"
    pytest.importorskip("onnx")
    with pytest.raises(ValueError, match=r"^opset: torch's ONNX exporter cannot write opset 99 \(.*99\)$"):
        export(ExportConfig(checkpoint=str(run), format="onnx", opset=99, check=0), tmp_path / "onnx")


@pytest.mark.integration
def test_command_line(run, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    ok = subprocess.run([sys.executable, "-m", "sfw_rl.export", f"checkpoint={run}", "format=onnx",
                         f"out_dir={tmp_path / 'out'}", "check=1000"], cwd=tmp_path, env=env, capture_output=True,
                        text=True, timeout=300)
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout)["max_abs_diff"] < 1e-5 and (tmp_path / "out" / "policy.onnx").exists()
    bad = subprocess.run([sys.executable, "-m", "sfw_rl.export", f"checkpoint={tmp_path / 'missing'}"],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2
    lines = bad.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("export: ") and "missing" in lines[0], bad.stderr
    # an export written to out_dir, and a refused one, leave no Hydra folder of their own behind
    assert not [p for p in (tmp_path / "outputs").rglob("*") if p.is_file()]
