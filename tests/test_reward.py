"""The reward (paper section 3.2 + the official code's caps and events), worked out by hand.

Every coefficient is distinct and none is the default, so a term computed with the wrong coefficient, a
missing cap or a swapped event changes a number below. Expected values are written out with ``math`` on
plain floats, never by calling the code under test.
"""

import math

import pytest
import torch

from sfw_rl.envs.config import RewardConfig
from sfw_rl.envs.reward import TERMS, reward_terms

CFG = RewardConfig(c_d=3.0, c_h=0.7, c_v=1.3, c_o=1.7, c_p=2.9, c_s=0.45, collision=-123.0, goal_bonus=11.0,
                   timeout_penalty=-37.0, proximity_cap=1.6, social_scale=4.0, social_cap=1.1,
                   person_range=7.5)
V_MAX = 0.6
LIDAR_MAX = 3.0


def row(prev=2.0, dist=1.6, pose=(1.0, 1.0, 0.0), goal=(1.0, 3.0), v=0.45, lidar=1.2, person=2.5, work=0.2,
        collided=False, reached=False, timed_out=False) -> dict:
    return dict(prev=prev, dist=dist, pose=pose, goal=goal, v=v, lidar=lidar, person=person, work=work,
                collided=collided, reached=reached, timed_out=timed_out)


def run(cfg: RewardConfig, rows: list[dict]) -> dict[str, list[float]]:
    def col(key, dtype=torch.float32):
        return torch.tensor([r[key] for r in rows], dtype=dtype)

    out = reward_terms(cfg, col("prev"), col("dist"), col("pose"), col("goal"), col("v"), V_MAX, col("lidar"),
                       LIDAR_MAX, col("person"), col("work"), col("collided", torch.bool),
                       col("reached", torch.bool), col("timed_out", torch.bool))
    return {k: v.tolist() for k, v in out.items()}


def by_hand(r: dict, cfg: RewardConfig = CFG) -> dict[str, float]:
    """The reward of one row, term by term, from the formulas."""
    x, y, yaw = r["pose"]
    phi = math.atan2(r["goal"][1] - y, r["goal"][0] - x) - yaw
    phi = math.atan2(math.sin(phi), math.cos(phi))
    proximity = 0.0 if r["person"] > cfg.person_range else min(1.0 / r["person"], cfg.proximity_cap)
    t = {
        "r_d": cfg.c_d * (r["prev"] - r["dist"]),
        "r_h": cfg.c_h * (1.0 - 2.0 * math.sqrt(abs(phi) / math.pi)),
        "r_v": cfg.c_v * (r["v"] - V_MAX) / V_MAX,
        "r_o": cfg.c_o * (min(r["lidar"], LIDAR_MAX) - LIDAR_MAX) / LIDAR_MAX,
        "r_p": -cfg.c_p * proximity,
        "r_s": -cfg.c_s * min(cfg.social_scale * r["work"], cfg.social_cap),
    }
    event = 0.0
    if r["reached"] and not r["collided"]:
        event = cfg.goal_bonus
    elif r["timed_out"] and not r["collided"]:
        event = cfg.timeout_penalty
    t["r_event"] = event
    t["reward"] = cfg.collision if r["collided"] else sum(t.values())
    return t


def test_every_term_of_a_plain_step_with_distinct_coefficients():
    t = run(CFG, [row()])
    # pose (1, 1, yaw 0), local goal (1, 3): straight to the left, phi = pi/2
    assert t["r_d"][0] == pytest.approx(3.0 * 0.4, abs=1e-5)  # 1.2
    assert t["r_h"][0] == pytest.approx(0.7 * (1 - 2 * math.sqrt(0.5)), abs=1e-5)  # -0.28995
    assert t["r_v"][0] == pytest.approx(1.3 * (0.45 - 0.6) / 0.6, abs=1e-5)  # -0.325
    assert t["r_o"][0] == pytest.approx(1.7 * (1.2 - 3.0) / 3.0, abs=1e-5)  # -1.02 (with c_p: -1.74)
    assert t["r_p"][0] == pytest.approx(-2.9 / 2.5, abs=1e-5)  # -1.16, below the cap
    assert t["r_s"][0] == pytest.approx(-0.45 * 4.0 * 0.2, abs=1e-5)  # -0.36, below the cap
    assert t["r_event"][0] == 0.0
    assert t["reward"][0] == pytest.approx(1.2 - 0.289949 - 0.325 - 1.02 - 1.16 - 0.36, abs=1e-4)


def test_caps_and_saturation():
    t = run(CFG, [row(person=0.25, work=0.5, lidar=5.0), row(person=0.0), row(person=math.inf)])
    assert t["r_p"][0] == pytest.approx(-2.9 * 1.6, abs=1e-5)  # 1/0.25 = 4 is capped at 1.6 (uncapped: -11.6)
    assert t["r_s"][0] == pytest.approx(-0.45 * 1.1, abs=1e-5)  # 4 * 0.5 = 2 is capped at 1.1 (uncapped: -0.9)
    assert t["r_o"][0] == pytest.approx(0.0, abs=1e-6)  # clearance beyond the LiDAR range saturates
    assert t["r_p"][1] == pytest.approx(-2.9 * 1.6, abs=1e-5)  # touching: the cap, not inf
    assert t["r_p"][2] == 0.0  # nobody around: no proximity penalty
    assert all(math.isfinite(v) for v in t["reward"])


def test_heading_term_is_symmetric_and_uses_the_wrapped_angle():
    # goal 120 degrees to the right, and a heading that wraps: yaw 170 degrees, goal at -170 degrees (20 apart)
    goal_right = (math.cos(-2 * math.pi / 3), math.sin(-2 * math.pi / 3))
    yaw = math.radians(170)
    goal_wrap = (math.cos(math.radians(-170)), math.sin(math.radians(-170)))
    t = run(CFG, [row(pose=(0.0, 0.0, 0.0), goal=goal_right), row(pose=(0.0, 0.0, yaw), goal=goal_wrap),
                  row(pose=(0.0, 0.0, 0.0), goal=(2.0, 0.0))])
    assert t["r_h"][0] == pytest.approx(0.7 * (1 - 2 * math.sqrt(2 / 3)), abs=1e-5)
    assert t["r_h"][1] == pytest.approx(0.7 * (1 - 2 * math.sqrt(20 / 180)), abs=1e-5)
    assert t["r_h"][2] == pytest.approx(0.7, abs=1e-6)  # facing the goal: the full heading reward


def test_goal_bonus_timeout_penalty_and_collision_are_exclusive():
    rows = [row(reached=True), row(timed_out=True), row(reached=True, timed_out=True),
            row(collided=True), row(collided=True, reached=True, timed_out=True), row(collided=True, timed_out=True)]
    t = run(CFG, rows)
    shaped = by_hand(row())["reward"]
    assert t["r_event"] == pytest.approx([11.0, -37.0, 11.0, 0.0, 0.0, 0.0])
    assert t["reward"][0] == pytest.approx(shaped + 11.0, abs=1e-4)  # the goal bonus, not the timeout penalty
    assert t["reward"][1] == pytest.approx(shaped - 37.0, abs=1e-4)
    assert t["reward"][2] == pytest.approx(shaped + 11.0, abs=1e-4)  # arriving on the last step is a success
    assert t["reward"][3:] == [-123.0, -123.0, -123.0]  # a collision replaces the whole step's reward


def test_many_rows_match_the_hand_formulas():
    rows = [row(prev=3.0, dist=3.4, pose=(2.0, -1.0, 2.5), goal=(0.5, 0.5), v=0.0, lidar=0.3, person=0.7, work=0.1),
            row(prev=0.5, dist=0.1, pose=(0.0, 0.0, -3.0), goal=(-1.0, -0.2), v=0.6, lidar=2.9, person=9.0, work=0.0),
            row(person=0.5, work=0.275, reached=True), row(lidar=0.0, person=1 / 1.6, timed_out=True)]
    got = run(CFG, rows)
    for i, r in enumerate(rows):
        want = by_hand(r)
        for k in (*TERMS, "reward"):
            assert got[k][i] == pytest.approx(want[k], abs=1e-4), (i, k)


def test_defaults_make_events_zero_and_collision_the_paper_value():
    t = run(RewardConfig(), [row(reached=True), row(timed_out=True), row(collided=True)])
    assert t["r_event"] == [0.0, 0.0, 0.0]
    assert t["reward"][2] == -400.0


def test_only_people_within_the_person_range_count():
    # person_range 7.5 (CFG): 7.4 m counts (1/7.4), 7.6 m and 9 m do not; the default range is 5 m
    t = run(CFG, [row(person=7.4), row(person=7.6), row(person=9.0)])
    assert t["r_p"] == pytest.approx([-2.9 / 7.4, 0.0, 0.0], abs=1e-6)
    default = RewardConfig()
    assert default.person_range == 5.0
    t = run(default, [row(person=4.9), row(person=5.1)])
    assert t["r_p"] == pytest.approx([-2.0 / 4.9, 0.0], abs=1e-6)
