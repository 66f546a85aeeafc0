"""The policy shipped under models/: it loads without training, reads the observation it was trained on,
and drives an episode with weights inside its ranges."""

from pathlib import Path

import pytest
import torch

from sfw_rl.evaluate import EvaluateConfig, adopt_policy_observation, evaluate_world
from sfw_rl.runs.policy_io import load_policy_and_config
from sfw_rl.worlds.config import EpisodeRef, ScenarioConfig
from sfw_rl.worlds.generator import resolve_scenarios

MODEL = Path(__file__).resolve().parents[1] / "models" / "sfw_sac_default" / "best.pt"


def test_shipped_policy_loads_and_drives_an_episode():
    assert MODEL.is_file(), f"{MODEL} is missing (README 'Results' says how it was made)"
    actor, trained = load_policy_and_config(MODEL)
    assert trained["env"]["observe_motion"] is True and trained["weights"]["initial"] == [1.5, 0.3, 1.0, 1.0, 1.0]
    cfg = EvaluateConfig(methods=["sfw_sac"], checkpoint=str(MODEL), runs=1, plots=False,
                         scenario=ScenarioConfig(source="named", world="default",
                                                 episodes=[EpisodeRef("default", "crossing")]))
    cfg.validate()
    adopt_policy_observation(cfg, trained, quiet=True)
    (world, scenarios), = resolve_scenarios(cfg.scenario, cfg.sim.robot.radius)
    res = evaluate_world(cfg, world, scenarios, [actor])
    assert res.methods == ["sfw_sac"] and bool(res.batch.success[0] | res.batch.timeout[0] | res.batch.collision[0])
    w = res.batch.trace.weights[res.batch.valid[:, 0], 0]
    low, high = torch.tensor(cfg.weights.low), torch.tensor(cfg.weights.high)
    assert ((w >= low - 1e-5) & (w <= high + 1e-5)).all() and w.std(0).max() > 0  # in range, and it adapts


@pytest.mark.integration
def test_several_checkpoints_beside_the_oracle_keep_their_own_rows():
    # two copies of one policy: sfw_sac@0 and sfw_sac@1 must give the same episodes (paired draws), and the
    # oracle's grid must not swallow their rows
    import csv
    import tempfile

    from sfw_rl.evaluate import main_impl

    cfg = EvaluateConfig(methods=["static_best", "oracle_static", "sfw_sac"], checkpoints=[str(MODEL), str(MODEL)],
                         runs=2, plots=False, oracle_grid=[[1.5, 0.3, 1.0, 1.0, 1.0], [1.0, 0.6, 0.8, 2.0, 0.0]],
                         scenario=ScenarioConfig(source="named", world="default",
                                                 episodes=[EpisodeRef("default", "crossing"),
                                                           EpisodeRef("default", "passing")]))
    cfg.validate()
    with tempfile.TemporaryDirectory() as d:
        main_impl(cfg, Path(d))
        runs = list(csv.DictReader(open(Path(d) / "runs.csv")))
    count = {m: sum(r["method"] == m for r in runs) for m in ("static_best", "oracle_static", "sfw_sac@0", "sfw_sac@1")}
    assert count == {"static_best": 4, "oracle_static": 4, "sfw_sac@0": 4, "sfw_sac@1": 4}
    a = [(r["episode"], r["run"], r["success"], r["path_length"]) for r in runs if r["method"] == "sfw_sac@0"]
    b = [(r["episode"], r["run"], r["success"], r["path_length"]) for r in runs if r["method"] == "sfw_sac@1"]
    assert a == b


def test_shipped_policy_exports_with_its_motion_features(tmp_path):
    import json

    from sfw_rl.export.exporter import ExportConfig, export

    out = export(ExportConfig(checkpoint=str(MODEL), format="torchscript", check=200), tmp_path)
    assert out["max_abs_diff"] < 1e-5
    meta = json.loads((tmp_path / "policy.json").read_text())
    assert meta["input"]["shape"] == [-1, 62]
    assert [o["name"] for o in meta["observation"][-3:]] == ["robot_speed", "robot_turn_rate", "robot_stalled_time"]
    assert meta["normalisation"]["motion"] == {"v_max": 0.6, "w_max": 1.5, "stall_scale": 10.0}
