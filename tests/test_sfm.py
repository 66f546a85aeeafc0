"""SFM forces and social work against the reference test vectors (sfw-reference section 1)."""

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
