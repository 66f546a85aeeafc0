"""The policy shipped under models/: it loads without training, reads the observation it was trained on,
and drives an episode with weights inside its ranges."""

from pathlib import Path

import torch

from sfw_rl.evaluate import EvaluateConfig, adopt_policy_observation, evaluate_world
from sfw_rl.policy_io import load_policy_and_config
from sfw_rl.worlds.generator import ScenarioConfig, resolve_scenarios

MODEL = Path(__file__).resolve().parents[1] / "models" / "sfw_sac_default" / "best.pt"


def test_shipped_policy_loads_and_drives_an_episode():
    assert MODEL.is_file(), f"{MODEL} is missing (README 'Results' says how it was made)"
    actor, trained = load_policy_and_config(MODEL)
    assert trained["env"]["observe_motion"] is True and trained["weights"]["initial"] == [1.5, 0.3, 1.0, 1.0, 1.0]
    cfg = EvaluateConfig(methods=["sfw_sac"], checkpoint=str(MODEL), runs=1, plots=False,
                         scenario=ScenarioConfig(source="named", world="default",
                                                 episodes=[{"world": "default", "scenario": "crossing"}]))
    cfg.validate()
    adopt_policy_observation(cfg, trained, quiet=True)
    (world, scenarios), = resolve_scenarios(cfg.scenario, cfg.sim.robot.radius)
    res = evaluate_world(cfg, world, scenarios, [actor])
    assert res.methods == ["sfw_sac"] and bool(res.batch.success[0] | res.batch.timeout[0] | res.batch.collision[0])
    w = res.batch.trace["weights"][res.batch.valid[:, 0], 0]
    low, high = torch.tensor(cfg.weights.low), torch.tensor(cfg.weights.high)
    assert ((w >= low - 1e-5) & (w <= high + 1e-5)).all() and w.std(0).max() > 0  # in range, and it adapts
