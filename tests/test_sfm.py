"""SFM forces and social work against the test vectors of docs/model.md section 1."""

import math

import torch

from sfw_rl.sim.sfm import SFMParams, obstacle_force, robot_interaction, social_force_pairs

P = SFMParams()
ROBOT = torch.tensor([[0.0, 0.0]], dtype=torch.float64)
ROBOT_V = torch.tensor([[0.5, 0.0]], dtype=torch.float64)
PED = torch.tensor([[2.0, 0.3]], dtype=torch.float64)
PED_V = torch.tensor([[-1.0, 0.0]], dtype=torch.float64)
POINTS = torch.tensor([[0.0, 1.0], [1.0, 1.0]], dtype=torch.float64)


def close(a, b, tol=1e-4):
    return torch.allclose(torch.as_tensor(a, dtype=torch.float64).flatten(),
                          torch.tensor(b, dtype=torch.float64), atol=tol)


def test_force_on_pedestrian_from_robot_no_side_preference():
    f = social_force_pairs(PED, PED_V, ROBOT, ROBOT_V, P, epsilon=0.0)
    assert close(f, [0.37966, 0.46238])
    assert abs(f.norm().item() - 0.59828) < 1e-4


def test_force_on_robot_from_pedestrian_with_side_preference():
    f = social_force_pairs(ROBOT, ROBOT_V, PED, PED_V, P)
    assert close(f, [-0.36882, -0.45638])
    assert abs(f.norm().item() - 0.58678) < 1e-4


def test_obstacle_force_summed_over_points():
    f = obstacle_force(ROBOT[0], 0.35, POINTS, None, P)
    assert close(f, [-0.03456, -0.42230])
    assert abs(f.norm().item() - 0.42371) < 1e-4


def test_obstacle_modes_mean_and_nearest():
    f_mean = obstacle_force(ROBOT[0], 0.35, POINTS, None, P, mode="mean")
    f_near = obstacle_force(ROBOT[0], 0.35, POINTS, None, P, mode="nearest")
    f_sum = obstacle_force(ROBOT[0], 0.35, POINTS, None, P)
    assert close(f_mean, (f_sum / 2).tolist(), 1e-9)
    only_first = obstacle_force(ROBOT[0], 0.35, POINTS[:1], None, P)
    assert close(f_near, only_first.tolist(), 1e-9)


def test_social_work_of_the_reference_step():
    _, _, _, work = robot_interaction(ROBOT, ROBOT_V, 0.35, PED.unsqueeze(0), PED_V.unsqueeze(0),
                                      torch.ones(1, 1, dtype=torch.bool), POINTS.unsqueeze(0), None, P)
    assert abs(work.item() - 1.60877) < 1e-4


def test_float32_matches_vectors():
    f = social_force_pairs(ROBOT.float(), ROBOT_V.float(), PED.float(), PED_V.float(), P)
    assert close(f, [-0.36882, -0.45638])


def test_coincident_agents_give_no_nan():
    pos = torch.zeros(1, 2, 2)
    vel = torch.zeros(1, 2, 2)
    f = social_force_pairs(pos, vel, pos, vel, P)
    assert torch.isfinite(f).all()
    o = obstacle_force(torch.zeros(1, 2), 0.35, torch.zeros(1, 3, 2), None, P)
    assert torch.isfinite(o).all()


def test_masked_pairs_and_points_contribute_nothing():
    mask = torch.zeros(1, 1, dtype=torch.bool)
    rs, ro, fr, work = robot_interaction(ROBOT.float(), ROBOT_V.float(), 0.35, PED.float().unsqueeze(0),
                                         PED_V.float().unsqueeze(0), mask, POINTS.float().unsqueeze(0),
                                         torch.zeros(1, 2, dtype=torch.bool), P)
    assert rs.abs().max() == 0 and ro.abs().max() == 0 and fr.abs().max() == 0
    assert abs(work.item()) < 1e-6


def test_goal_force_by_hand_outside_and_inside_the_goal_radius():
    from sfw_rl.sim.sfm import goal_force

    pos = torch.tensor([[1.0, 2.0], [4.0, 5.9]], dtype=torch.float64)
    vel = torch.tensor([[0.3, -0.1], [-0.6, 0.2]], dtype=torch.float64)
    goal = torch.tensor([[4.0, 6.0], [4.0, 6.0]], dtype=torch.float64)
    f = goal_force(pos, vel, goal, torch.tensor([0.6, 0.6], dtype=torch.float64), P)
    # outside: w_g / tau * (v0 (g - p) / |g - p| - v) = 4 * (0.6 * (3, 4) / 5 - (0.3, -0.1)) = (0.24, 2.32)
    # inside the 0.3 m goal radius (0.1 m away): only damping, -v / tau = (1.2, -0.4)
    assert f.shape == (2, 2)
    assert close(f, [0.24, 2.32, 1.2, -0.4], 1e-9)


def test_social_force_pairs_shape_and_every_pair_translated():
    # agents [N=2] and sources [M=3] in a frame shifted by (5, -3): each pair gives the reference forces
    shift = torch.tensor([5.0, -3.0], dtype=torch.float64)
    pos = torch.stack([PED[0], PED[0] + torch.tensor([0.0, 10.0], dtype=torch.float64)]) + shift
    vel = torch.cat([PED_V, PED_V])
    src = torch.stack([ROBOT[0], ROBOT[0] + torch.tensor([30.0, 0.0], dtype=torch.float64),
                       ROBOT[0] + torch.tensor([0.0, 10.0], dtype=torch.float64)]) + shift
    src_v = torch.cat([ROBOT_V, ROBOT_V, ROBOT_V])
    f = social_force_pairs(pos, vel, src, src_v, P, epsilon=0.0)
    assert f.shape == (2, 3, 2)
    assert close(f[0, 0], [0.37966, 0.46238]) and close(f[1, 2], [0.37966, 0.46238])
    assert f[0, 1].norm() < 1e-6 and f[1, 1].norm() < 1e-6  # 28 m away: nothing
    assert 0 < f[0, 2].norm() < f[0, 0].norm()  # farther source (10 m across): weaker, but not the same pair


def test_robot_interaction_terms_in_a_shifted_frame():
    # the reference step moved to robot (1, -2): robot social force (side preference 0.005), force on the person
    # (work epsilon 0), obstacle force (summed), and their social work 1.60877
    shift = torch.tensor([1.0, -2.0], dtype=torch.float64)
    rs, ro, fr, work = robot_interaction(ROBOT + shift, ROBOT_V, 0.35, (PED + shift).unsqueeze(0), PED_V.unsqueeze(0),
                                         torch.ones(1, 1, dtype=torch.bool), (POINTS + shift).unsqueeze(0), None, P)
    assert close(rs, [-0.36882, -0.45638])
    assert close(fr, [0.37966, 0.46238])
    assert close(ro, [-0.03456, -0.42230])
    assert abs(work.item() - 1.60877) < 1e-4


def test_social_work_sums_norms_and_honours_the_mask():
    from sfw_rl.sim.sfm import social_work

    f64 = {"dtype": torch.float64}
    people = torch.tensor([[1.0, 0.0], [0.0, 2.0], [0.6, 0.8]], **f64)
    w = social_work(torch.tensor([3.0, 4.0], **f64), torch.tensor([0.0, -0.5], **f64), people,
                    torch.tensor([True, False, True]))
    assert abs(w.item() - (5.0 + 0.5 + 1.0 + 1.0)) < 1e-8  # the masked person's 2.0 is left out
    assert abs(social_work(torch.tensor([3.0, 4.0], **f64), torch.zeros(2, **f64), people).item() - 9.0) < 1e-8
    zero = social_work(torch.zeros(2, **f64), torch.zeros(2, **f64), torch.zeros(2, 2, **f64))
    assert abs(zero.item()) < 1e-15  # no force: exactly no work (the norm's epsilon is taken back out)


def test_mutual_social_force_sums_the_reference_pair_both_ways():
    from sfw_rl.sim.sfm import mutual_social_force, upper_pairs

    # people 0 and 1 are the reference pair (side preference 0.005 on both: equal and opposite forces),
    # person 2 is 40 m away (no force), person 3 stands on top of person 0 but is masked out
    px = torch.tensor([[0.0, 2.0, 40.0, 0.1]], dtype=torch.float64)
    py = torch.tensor([[0.0, 0.3, 0.0, 0.0]], dtype=torch.float64)
    vx = torch.tensor([[0.5, -1.0, 0.0, 0.0]], dtype=torch.float64)
    vy = torch.zeros(1, 4, dtype=torch.float64)
    mask = torch.tensor([[True, True, True, False]])
    from sfw_rl.sim.sfm import pair_validity

    valid = pair_validity(mask, upper_pairs(4), torch.float64)  # what the planner passes, once per plan
    assert valid.tolist() == [[1.0, 1.0, 0.0, 1.0, 0.0, 0.0]]  # pairs 01 02 03 12 13 23
    for pairs, pair_valid in ((None, None), (upper_pairs(4), None), (upper_pairs(4), valid)):
        fx, fy = mutual_social_force(px, py, vx, vy, mask, P, pairs, pair_valid)
        assert fx.shape == fy.shape == (1, 4)
        assert close(torch.stack((fx[0, :2], fy[0, :2]), -1), [-0.36882, -0.45638, 0.36882, 0.45638])
        assert abs(fx[0, 2].item()) < 1e-9 and abs(fy[0, 2].item()) < 1e-9
        assert fx[0, 3].item() == 0.0 and fy[0, 3].item() == 0.0
    # the planner's people-first layout [people, rows, candidates] (agents_first: the pairs as whole slabs,
    # one wide matmul) gives the same numbers, with the reference pair's forces in every candidate
    wide = [t.expand(3, 5, 4).contiguous() for t in (px, py, vx, vy)]
    by_people = mutual_social_force(*wide, mask, P, upper_pairs(4), valid)
    first = [t.permute(2, 0, 1).contiguous() for t in wide]
    people_first = mutual_social_force(*first, mask.permute(1, 0).unsqueeze(-1), P, upper_pairs(4),
                                       valid.permute(1, 0).unsqueeze(-1), agents_first=True)
    assert all((a - b.permute(1, 2, 0)).abs().max().item() < 1e-15
               for a, b in zip(by_people, people_first, strict=True))
    from_mask = mutual_social_force(*first, mask.permute(1, 0).unsqueeze(-1), P, agents_first=True)
    assert all(torch.equal(a, b) for a, b in zip(people_first, from_mask, strict=True))
    by_candidates = [f.permute(1, 2, 0) for f in people_first]
    assert close(torch.stack((by_candidates[0][2, 4, :2], by_candidates[1][2, 4, :2]), -1),
                 [-0.36882, -0.45638, 0.36882, 0.45638])


def test_obstacle_modes_with_masked_points():
    pts = torch.tensor([[0.0, 0.5], [1.0, 1.0], [0.0, 1.0]], dtype=torch.float64)  # the first is masked out
    mask = torch.tensor([False, True, True])
    one_point = obstacle_force(ROBOT[0], 0.35, pts[2:], None, P)
    second = obstacle_force(ROBOT[0], 0.35, pts[1:2], None, P)
    near = obstacle_force(ROBOT[0], 0.35, pts, mask, P, mode="nearest")  # (0, 1) is the nearest unmasked point
    assert close(near, one_point.tolist(), 1e-12)
    mean = obstacle_force(ROBOT[0], 0.35, pts, mask, P, mode="mean")
    assert close(mean, ((one_point + second) / 2).tolist(), 1e-12)
    only = obstacle_force(ROBOT[0], 0.35, pts, torch.tensor([False, False, True]), P, mode="mean")
    assert close(only, one_point.tolist(), 1e-12)  # the mean of one point is that point's force
    total = obstacle_force(ROBOT[0], 0.35, pts, mask, P)
    assert close(total, [-0.03456, -0.42230])  # summed: the reference's two points, the masked one left out
    radius = torch.tensor([0.35], dtype=torch.float64)  # per-agent radius as a tensor
    assert close(obstacle_force(ROBOT, radius, pts.unsqueeze(0), mask.unsqueeze(0), P), [-0.03456, -0.42230])


def test_mutual_social_force_turned_and_shifted_and_with_two_people():
    from sfw_rl.sim.sfm import mutual_social_force

    # the reference pair turned by +90 degrees and moved to (1, 2): A (1, 2) walking +y at 0.5, B 2 m further
    # along +y and 0.3 m to -x walking -y; the forces turn with the frame: (0.45638, -0.36882) on A
    px = torch.tensor([[1.0, 0.7]], dtype=torch.float64)
    py = torch.tensor([[2.0, 4.0]], dtype=torch.float64)
    vx = torch.zeros(1, 2, dtype=torch.float64)
    vy = torch.tensor([[0.5, -1.0]], dtype=torch.float64)
    fx, fy = mutual_social_force(px, py, vx, vy, torch.ones(1, 2, dtype=torch.bool), P)
    assert close(torch.stack((fx[0], fy[0]), -1), [0.45638, -0.36882, -0.45638, 0.36882])


def test_obstacle_force_per_agent_radii_and_nearest_per_agent():
    # two agents [1, 2] with their own radii and their own three points each; "nearest" picks per agent
    pos = torch.tensor([[[0.0, 0.0], [10.0, 0.0]]], dtype=torch.float64)
    radius = torch.tensor([[0.35, 0.2]], dtype=torch.float64)
    pts = torch.tensor([[[[0.0, 1.0], [1.0, 1.0], [5.0, 5.0]], [[10.0, 2.0], [10.5, 0.0], [13.0, 0.0]]]],
                       dtype=torch.float64)
    total = obstacle_force(pos, radius, pts, None, P)
    assert total.shape == (1, 2, 2)
    assert close(total[0, 0], [-0.03456, -0.42230], 1e-4)  # the reference (the far point adds ~1e-13)
    near = obstacle_force(pos, radius, pts, None, P, mode="nearest")
    # agent 1: nearest point (10.5, 0) at 0.5 m: 10 exp(-(0.5 - 0.2) / 0.2) along -x
    assert close(near[0, 1], [-10.0 * math.exp(-1.5), 0.0], 1e-9)
    assert close(near[0, 0], obstacle_force(pos[0, 0], 0.35, pts[0, 0, :1], None, P).tolist(), 1e-12)


def test_sfm_params_refuse_bad_values_naming_them():
    import pytest

    with pytest.raises(ValueError, match=r"sfm.relaxation_time: must be > 0, got 0.0"):
        SFMParams(relaxation_time=0.0)
    with pytest.raises(ValueError, match=r"sfm.obstacle_mode: expected one of .*got 'closest'"):
        SFMParams(obstacle_mode="closest")


def test_wrap_angle_keeps_angles_inside_and_takes_whole_turns_off_the_rest():
    from sfw_rl.sim.geometry import wrap_angle

    inside = torch.linspace(-math.pi, math.pi, 100_001)[:-1]  # [-pi, pi): bit for bit
    assert torch.equal(wrap_angle(inside), inside)
    far = torch.linspace(-40.0, 40.0, 400_001, dtype=torch.float64)
    ref = torch.remainder(far + math.pi, 2 * math.pi) - math.pi
    wrapped = wrap_angle(far.float()).double()
    assert (wrapped - ref).abs().max().item() < 1e-5
    assert wrapped.min().item() >= -math.pi and wrapped.max().item() < math.pi
    turned = wrap_angle(torch.tensor([3 * math.pi / 2, -3 * math.pi / 2], dtype=torch.float64))
    assert (turned - torch.tensor([-math.pi / 2, math.pi / 2], dtype=torch.float64)).abs().max().item() < 1e-15
