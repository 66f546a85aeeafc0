"""A planner decision worked out by hand: the social weight flips the choice (SFW swerves, DWA does not).

The case is small enough to score on paper. One rollout step of 0.5 s, a 2 x 3 candidate grid
{0, 0.6} m/s x {0, +-1.5} rad/s without (0, 0), acceleration limits so high that every candidate reaches its
velocity at once, open space (costmap 0, no laser points) and one person walking +x at 0.4 m/s, the
predicted people's desired speed, so the naive-goal force is zero and only the robot's push bends the
person's prediction. The robot at (10, 10) drives +x at 0.6 m/s toward a waypoint 2 m ahead; the person is
at (11.2, 9.8), just right of the straight line. Every cost term is computed below from the formulas
(unicycle with midpoint heading, squared waypoint distance, heading / pi, Moussaid social force with
lightsfm constants, the person's SFM step), never by the planner. The config is built field by field so
that it does not follow defaults that may change.
"""

import math

import pytest
import torch

from sfw_rl.planner.config import PlannerConfig
from sfw_rl.planner.perception import PlannerInput
from sfw_rl.planner.sfw import SFWPlanner
from sfw_rl.sim.maps import build_world_tensors
from sfw_rl.sim.world import parse_world
from tests.conftest import room_world

DT = 0.5
V, W = 0.6, 1.5
START = (10.0, 10.0, 0.0)
WAYPOINT = (12.0, 10.0)
PERSON_RIGHT = (11.2, 9.8)
PERSON_LEFT = (11.2, 10.2)
PERSON_VEL = (0.4, 0.0)
CANDIDATES = [(0.0, W), (0.0, -W), (V, 0.0), (V, W), (V, -W)]  # the planner's enumeration order
# lightsfm social force constants (A = planner.sfm_people_weight), side preference of the robot's force
A, LAMBDA, GAMMA, N, N_PRIME, EPS = 2.1, 2.0, 0.35, 2.0, 3.0, 0.005


def planner_config() -> PlannerConfig:
    cfg = PlannerConfig(
        name="hand", device="cpu", dtype="float64", rate_hz=10.0, v_max=V, v_min=0.08, w_max=W, min_rot_vel=0.52,
        max_trans_acc=100.0, max_rot_acc=100.0, n_v=2, n_w=3, sim_time=DT, sim_granularity=DT,
        prediction="exact", wp_tolerance=2.0, xy_goal_tolerance=0.2, approach_distance=1.5, robot_radius=0.4,
        people_radius=0.35, naive_goal_time=1.0, people_velocity=0.4, perception_range=5.0, laser_range=3.0,
        laser_stride=1, filter_people_points=True, inflation_radius=0.55, cost_scaling=3.0, inscribed_radius=None,
        obstacle_mode="mean", sfm_goal_weight=2.0, sfm_obstacle_weight=10.0, sfm_people_weight=A,
        weights=[1.0, 0.6, 0.8, 2.0, 2.0], tie_eps=1e-5, compile=False)
    # settings other work may add: keep this case on the static-map costmap and the plain collision test
    for name, value in (("costmap", "static"), ("person_margin", 0.0), ("wall_margin", 0.0), ("safety_margin", 0.0),
                        ("predict_standing", False), ("recovery", False)):
        if hasattr(cfg, name):
            setattr(cfg, name, value)
    return cfg


@pytest.fixture(scope="module")
def planner() -> SFWPlanner:
    world = parse_world(room_world(size=20.0, scenarios={"s": {"robot": {"start": list(START), "goal": [18, 10]}}}))
    return SFWPlanner(planner_config(), build_world_tensors(world, "cpu"))


def planner_input(person) -> PlannerInput:
    f = torch.float64
    return PlannerInput(pose=torch.tensor([START], dtype=f), vel=torch.tensor([[V, 0.0]], dtype=f),
                        waypoint=torch.tensor([WAYPOINT], dtype=f), goal=torch.tensor([[18.0, 10.0]], dtype=f),
                        people_pos=torch.tensor([[person]], dtype=f), people_vel=torch.tensor([[PERSON_VEL]], dtype=f),
                        people_mask=torch.tensor([[True]]), people_radius=torch.tensor([[0.35]], dtype=f),
                        laser_points=torch.zeros(1, 1, 2, dtype=f), laser_mask=torch.tensor([[False]]))


# ------------------------------------------------------------------ the hand computation


def wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def social_force(p, vp, q, vq, eps):
    """Moussaid (2009) force on the agent at p (velocity vp) from the agent at q (velocity vq)."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    d = math.hypot(dx, dy)
    ex, ey = dx / d, dy / d
    Dx, Dy = LAMBDA * (vp[0] - vq[0]) + ex, LAMBDA * (vp[1] - vq[1]) + ey
    nd = math.hypot(Dx, Dy)
    tx, ty = Dx / nd, Dy / nd
    B = GAMMA * nd
    theta = wrap(math.atan2(ey, ex) - math.atan2(ty, tx))
    theta = wrap(theta + eps * B)
    fv = -math.exp(-d / B - (N_PRIME * B * theta) ** 2)
    sign = (theta > 0) - (theta < 0)
    ft = -sign * math.exp(-d / B - (N * B * theta) ** 2)
    return A * (fv * tx + ft * -ty), A * (fv * ty + ft * tx)


def person_after_step(person):
    """The person's predicted position and velocity after one step: the naive goal p + 1 s * v lies 0.4 m
    ahead (outside the 0.35 m goal radius) and the desired speed is 0.4 m/s, so the goal force
    w_g (v0 (g - p)/|g - p| - v) / tau is zero; the robot's push at the start (side preference 0.005) changes
    the velocity, which is then capped at the desired speed."""
    x0, y0, th0 = START
    fx, fy = social_force(person, PERSON_VEL, (x0, y0), (V * math.cos(th0), V * math.sin(th0)), EPS)
    vx, vy = PERSON_VEL[0] + fx * DT, PERSON_VEL[1] + fy * DT
    scale = min(1.0, 0.4 / math.hypot(vx, vy))
    vx, vy = vx * scale, vy * scale
    return (person[0] + vx * DT, person[1] + vy * DT), (vx, vy)


def hand_terms(person) -> list[list[float]]:
    """[C_d, C_h, C_v, C_o, C_s] of each candidate after one 0.5 s step."""
    x0, y0, th0 = START
    q, vq = person_after_step(person)
    out = []
    for v, w in CANDIDATES:
        mid = th0 + 0.5 * w * DT
        x, y, th = x0 + v * math.cos(mid) * DT, y0 + v * math.sin(mid) * DT, wrap(th0 + w * DT)
        dx, dy = WAYPOINT[0] - x, WAYPOINT[1] - y
        c_d = dx * dx + dy * dy
        c_h = abs(wrap(math.atan2(dy, dx) - th)) / math.pi
        c_v = abs(V - v) / V
        vr = (v * math.cos(th), v * math.sin(th))
        on_robot = social_force((x, y), vr, q, vq, EPS)
        on_person = social_force(q, vq, (x, y), vr, 0.0)
        work = math.hypot(*on_robot) + math.hypot(*on_person)  # no obstacle points: no obstacle force
        out.append([c_d, c_h, c_v, 0.0, work * DT / 0.25])  # C_s in units of the reference's 0.25 s step
    return out


def hand_choice(terms, weights) -> int:
    totals = [sum(w * t for w, t in zip(weights, row, strict=True)) for row in terms]
    return min(range(len(totals)), key=totals.__getitem__)


def test_hand_social_force_matches_the_reference_vectors():
    # the helper itself, checked on the reference's published vectors (robot (0,0) v (0.5,0); person (2,0.3) v (-1,0))
    assert social_force((2.0, 0.3), (-1.0, 0.0), (0.0, 0.0), (0.5, 0.0), 0.0) == pytest.approx((0.37966, 0.46238),
                                                                                                abs=1e-4)
    assert social_force((0.0, 0.0), (0.5, 0.0), (2.0, 0.3), (-1.0, 0.0), 0.005) == pytest.approx(
        (-0.36882, -0.45638), abs=1e-4)


def test_planner_scores_every_candidate_as_worked_out_by_hand(planner):
    out = planner.plan(planner_input(PERSON_RIGHT), torch.tensor([[1.0, 0.6, 0.8, 2.0, 2.0]]))
    assert planner.candidates.flatten().tolist() == pytest.approx([x for c in CANDIDATES for x in c])
    assert out.valid.all()
    for got, want in zip(out.terms[0].tolist(), hand_terms(PERSON_RIGHT), strict=True):
        assert got == pytest.approx(want, abs=1e-4)


@pytest.mark.parametrize(("person", "swerve"), [(PERSON_RIGHT, W), (PERSON_LEFT, -W)])
def test_sfw_swerves_away_from_the_person_and_dwa_goes_straight(planner, person, swerve):
    terms = hand_terms(person)
    sfw, dwa = [1.0, 0.6, 0.8, 2.0, 2.0], [1.0, 0.6, 0.8, 2.0, 0.0]
    # by hand: straight on is best without the social term (closest to the waypoint, facing it) ...
    assert CANDIDATES[hand_choice(terms, dwa)] == (V, 0.0)
    # ... but it drives at the person: its social work is the largest, and SFW turns away from the person
    assert CANDIDATES[hand_choice(terms, sfw)] == (V, swerve)
    for weights, want in ((dwa, (V, 0.0)), (sfw, (V, swerve))):
        out = planner.plan(planner_input(person), torch.tensor([weights]))
        assert tuple(out.cmd[0].tolist()) == pytest.approx(want), weights


def test_choice_flips_where_the_hand_computed_social_weight_says(planner):
    terms = hand_terms(PERSON_RIGHT)
    straight, left = terms[2], terms[3]
    base = [1.0, 0.6, 0.8, 2.0]
    # J_straight(w_s) = J_left(w_s) at w_s* = (J0_left - J0_straight) / (C_s_straight - C_s_left)
    j0 = [sum(w * t for w, t in zip(base, row[:4], strict=True)) for row in (straight, left)]
    w_star = (j0[1] - j0[0]) / (straight[4] - left[4])
    assert 0.05 < w_star < 0.5
    for w_s, want in ((0.9 * w_star, (V, 0.0)), (1.1 * w_star, (V, W))):
        out = planner.plan(planner_input(PERSON_RIGHT), torch.tensor([[*base, w_s]]))
        assert tuple(out.cmd[0].tolist()) == pytest.approx(want), w_s
