"""The validation set training evaluates on: 64 fixed generated scenarios of the training world, none of
them a training scenario and none near a held-out test episode, composed by ``conf/train.yaml``."""

from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir

from sfw_rl.config import register
from sfw_rl.worlds.generator import holdout_conflict, resolve_scenarios

register()
ROOT = Path(__file__).resolve().parents[1]


def _compose(*overrides: str):
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose("train", overrides=list(overrides))


@pytest.mark.integration
def test_validation_is_disjoint_from_training_and_test_episodes():
    cfg = _compose("+experiment=sac_default")
    assert cfg.evaluation.episodes == [] and cfg.evaluation.scenario.seed != cfg.scenario.seed
    (world, val), = resolve_scenarios(cfg.evaluation.scenario, 0.4)
    (_, train), = resolve_scenarios(cfg.scenario, 0.4)
    assert world.name == "paper_train" and len(val) == 64 and len({s.name for s in val}) == 64
    assert not {s.name for s in val} & {s.name for s in train}
    assert not {s.name for s in val} & set(world.scenarios)  # no hand-made scenario (test episodes included)
    ends = lambda ss: np.array([[*s.start[:2], *s.goal[:2]] for s in ss])  # noqa: E731
    gap = np.abs(ends(val)[:, None, :] - ends(train)[None, :, :]).max(-1)  # [64, 1004] worst coordinate
    assert gap.min() > 0.05  # no validation start + goal repeats a training one
    held = [world.scenarios[h] for h in cfg.scenario.generator.holdout]
    assert [h.name for h in held] == [f"ep{i:02d}" for i in range(1, 7)]
    assert all(holdout_conflict(s.start, s.goal, held, cfg.scenario.generator.holdout_tolerance) is None for s in val)
    again = resolve_scenarios(cfg.evaluation.scenario, 0.4)[0][1]
    assert [s.start for s in again] == [s.start for s in val]  # fixed: the same 64 every time
