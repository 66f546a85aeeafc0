"""The hand-made baselines of ``evaluate``: the stall rule's clock, the oracle's choice, and the evaluation
that uses them (the oracle is at least as good as every grid set on every episode)."""

import csv
import math
from types import SimpleNamespace

import pytest
import torch

from sfw_rl.baselines import StallRule, StallRuleConfig, default_oracle_grid, oracle_choice
from sfw_rl.constants import DWA_WEIGHTS, SFW_WEIGHTS, STATIC_BEST_WEIGHTS
from sfw_rl.evaluate import EvaluateConfig, adopt_policy_observation, main_impl
from sfw_rl.worlds.config import ScenarioConfig


class FakeEnv:
    """Just what the rule reads: the batch size, the sim clock and the env's stall clock."""

    def __init__(self, b: int):
        self.batch_size = torch.Size([b])
        self.device = torch.device("cpu")
        self.sim = SimpleNamespace(state=SimpleNamespace(t=torch.zeros(b)))
        self.stalled = torch.zeros(b)

    def at(self, t: float, stalled: list[float]) -> None:
        self.sim.state.t = torch.full((len(stalled),), t)
        self.stalled = torch.tensor(stalled)


def test_stall_rule_switches_after_the_stall_and_holds():
    env = FakeEnv(2)
    rule = StallRule(StallRuleConfig(weights=[1.5, 0.3, 1.0, 1.0, 1.2], social=0.4, after=1.5, hold=3.0), env)
    social = []
    # row 0 stands still from t = 0; row 1 keeps moving
    for t in (0.0, 0.5, 1.0, 1.5, 2.0, 4.0, 4.5, 5.0):
        env.at(t, [t, 0.0])
        w = rule(None)
        assert w[1].tolist() == pytest.approx([1.5, 0.3, 1.0, 1.0, 1.2])
        assert w[0, :4].tolist() == pytest.approx([1.5, 0.3, 1.0, 1.0])
        social.append(round(float(w[0, 4]), 6))
    # on at t = 1.5 (stalled 1.5 s) for 3 s: off again at t = 4.5, then at once back on (still stalled)
    assert social == [1.2, 1.2, 1.2, 0.4, 0.4, 0.4, 0.4, 0.4]
    env2 = FakeEnv(1)
    rule2 = StallRule(StallRuleConfig(social=0.5, after=1.0, hold=2.0), env2)
    out = []
    for t, stalled in ((0.0, 0.0), (1.0, 1.0), (1.5, 0.0), (2.5, 0.0), (3.0, 0.0)):
        env2.at(t, [stalled])
        out.append(round(float(rule2(None)[0, 4]), 6))
    # once on it holds for 2 s although the robot moves again at 1.5; off from t = 3.0
    assert out == [1.0, 0.5, 0.5, 0.5, 1.0]


def test_stall_rule_config_is_checked():
    with pytest.raises(ValueError, match="stall_rule.weights"):
        StallRuleConfig(weights=[1.0, 1.0]).validate()
    with pytest.raises(ValueError, match="stall_rule.social"):
        StallRuleConfig(hold=0.0).validate()


def test_oracle_picks_most_successes_then_shortest_time_per_scenario():
    # scenario 0: set 1 succeeds twice (times 20, 22), set 0 once; scenario 1: both twice, set 0 faster
    # (mean 15 vs 18); scenario 2: nothing succeeds, the lowest index wins
    rows = [  # (scenario, grid index, success, time)
        (0, 0, True, 10.0), (0, 0, False, 90.0), (0, 1, True, 20.0), (0, 1, True, 22.0),
        (1, 0, True, 14.0), (1, 0, True, 16.0), (1, 1, True, 17.0), (1, 1, True, 19.0),
        (2, 0, False, 90.0), (2, 0, False, 90.0), (2, 1, False, 90.0), (2, 1, False, 90.0),
    ]
    s, k, ok, t = (torch.tensor(c) for c in zip(*rows, strict=True))
    keep = oracle_choice(ok, t, s, k, 2)
    assert keep.tolist() == [False, False, True, True, True, True, False, False, True, True, False, False]


def test_the_default_grid_holds_dwa_sfw_and_static_best():
    grid = [tuple(w) for w in default_oracle_grid()]
    assert len(grid) == 8
    for w in (SFW_WEIGHTS, DWA_WEIGHTS, STATIC_BEST_WEIGHTS):
        assert tuple(w) in grid


@pytest.mark.integration
def test_oracle_is_at_least_every_grid_set_on_every_episode(tmp_path):
    grid = [list(STATIC_BEST_WEIGHTS), list(DWA_WEIGHTS)]
    cfg = EvaluateConfig(methods=["static_best", "dwa", "oracle_static", "stall_rule"], runs=2, plots=False,
                         oracle_grid=grid, scenario=ScenarioConfig(source="named", world="default", episodes=[]))
    cfg.validate()
    main_impl(cfg, tmp_path)
    runs = list(csv.DictReader(open(tmp_path / "runs.csv")))
    episodes = sorted({r["episode"] for r in runs})
    assert episodes and all(sum(r["method"] == "oracle_static" for r in runs if r["episode"] == e) == 2
                            for e in episodes)
    for e in episodes:
        wins = {m: sum(r["success"] == "True" for r in runs if r["episode"] == e and r["method"] == m)
                for m in ("static_best", "dwa", "oracle_static")}
        assert wins["oracle_static"] == max(wins["static_best"], wins["dwa"]), (e, wins)
    md = (tmp_path / "table.md").read_text()
    assert "oracle_static is an upper bound" in md and "| stall_rule |" in md.replace("**", "")


def test_sfw_sac_rows_use_the_weights_and_observation_the_policy_was_trained_with():
    cfg = EvaluateConfig()
    trained = {"weights": {"low": [0.75, 0.1, 0.5, 0.5, 0.0], "high": [2.25, 0.5, 1.5, 1.5, 2.0],
                           "initial": [1.5, 0.3, 1.0, 1.0, 1.0]},
               "env": {"people_observed": 3, "observe_motion": True, "stall_scale": 5.0}}
    adopt_policy_observation(cfg, trained)
    assert cfg.weights.initial == [1.5, 0.3, 1.0, 1.0, 1.0] and cfg.weights.high[0] == 2.25
    assert cfg.env.people_observed == 3 and cfg.env.stall_scale == 5.0 and cfg.env.observe_motion
    old = EvaluateConfig()
    adopt_policy_observation(old, {"env": {"people_observed": 4}})  # saved before the motion features
    assert old.env.observe_motion is False and not math.isnan(old.env.stall_scale)


def test_paired_reset_gives_rows_of_one_draw_id_the_same_episode():
    from sfw_rl.sim.config import SimConfig
    from sfw_rl.sim.simulator import Simulator
    from sfw_rl.sim.world import load_world

    sim = Simulator(load_world("default"), SimConfig(seed=3), 4)
    st = sim.reset(None, torch.tensor([1, 1, 1, 2]), torch.tensor([5, 7, 5, 5]))
    pose, peds = st.pose.clone(), st.ped_pos.clone()
    assert torch.equal(pose[0], pose[2]) and torch.equal(peds[0], peds[2])  # same id, same scenario
    assert not torch.equal(pose[0], pose[1])  # same scenario, another draw
    # the draws do not depend on which rows hold which id, only on the set of ids
    sim2 = Simulator(load_world("default"), SimConfig(seed=3), 4)
    st2 = sim2.reset(None, torch.tensor([1, 1, 1, 2]), torch.tensor([7, 5, 5, 5]))
    assert torch.equal(st2.pose[1], pose[0]) and torch.equal(st2.pose[0], pose[1])
