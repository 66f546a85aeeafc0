"""The agent's observation with a hand-placed robot, goal and people in range, worked out by hand.

Layout (raw): goal angle, goal distance [2] | previous weights [5] | 4 x (angle, distance, speed, orientation)
of the closest people within range, robot frame, nearest first, padded at the range [16] | 36 sectors [36].
Angles are counter-clockwise positive (a person or goal on the robot's left has a positive angle).
"""

import math

import pytest
import torch

from sfw_rl.envs.config import EnvConfig, RewardConfig, WeightsConfig
from sfw_rl.envs.observation import normalise, observe
from sfw_rl.envs.sfw_env import EnvParts, SFWEnv
from sfw_rl.sim.config import SimConfig
from sfw_rl.sim.world import parse_world
from tests.conftest import room_world

K, RANGE = 4, 5.0
WEIGHTS = [0.3, 0.9, 0.5, 1.7, 2.6]


def wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def approx(x, abs=1e-5):
    return pytest.approx(x, abs=abs)


def test_hand_placed_people_goal_and_padding():
    # robot at (2, 3) facing +y (yaw pi/2): its left is -x, its right is +x
    pose = torch.tensor([[2.0, 3.0, math.pi / 2]])
    goal = torch.tensor([[2.0 - 1.0, 3.0 + math.sqrt(3.0)]])  # world bearing 120 deg: 30 deg to the LEFT
    # slots in no particular order: B (3 m, left), D (6 m: out of range), A (1 m, ahead), E (masked out), C (2 m)
    people = torch.tensor([[[-1.0, 3.0], [2.0, -3.0], [2.0, 4.0], [2.5, 3.0], [4.0, 3.0]]])
    vel = torch.tensor([[[-1.0, 0.0], [0.0, 0.0], [0.3, 0.4], [0.0, 0.0], [0.0, 1.0]]])
    mask = torch.tensor([[True, True, True, False, True]])
    sectors = torch.linspace(0.0, 3.0, 36).unsqueeze(0)
    raw = observe(pose, goal, torch.tensor([WEIGHTS]), people, vel, mask, sectors, K, RANGE)[0]
    assert raw.shape == (59,)
    assert raw[0].item() == approx(math.pi / 6)  # + : on the left
    assert raw[1].item() == approx(2.0)
    assert raw[2:7].tolist() == approx(WEIGHTS)
    slots = raw[7:23].reshape(4, 4).tolist()
    # A: 1 m straight ahead; walks (0.3, 0.4) in the world: 0.5 m/s, heading atan2(0.4, 0.3) - 90 deg (right)
    assert slots[0] == approx([0.0, 1.0, 0.5, math.atan2(0.4, 0.3) - math.pi / 2])
    # C: 2 m to the right (-90 deg); walks +y, the robot's own heading: orientation 0
    assert slots[1] == approx([-math.pi / 2, 2.0, 1.0, 0.0])
    # B: 3 m to the left (+90 deg); walks -x, i.e. toward the robot's left: orientation +90 deg
    assert slots[2] == approx([math.pi / 2, 3.0, 1.0, math.pi / 2])
    # nobody else within 5 m (D is 6 m away, E is not present): padded at the range
    assert slots[3] == approx([0.0, 5.0, 0.0, 0.0])
    assert raw[23:].tolist() == approx(sectors[0].tolist())


def test_top_k_nearest_first_with_yaw_and_fewer_slots_than_k():
    yaw = -2.0
    pose = torch.tensor([[0.5, -1.0, yaw], [0.0, 0.0, 0.0]])
    goal = torch.tensor([[-3.0, -4.0], [0.0, -1.0]])  # row 1: straight to the right, -90 deg
    offsets = [(4.0, 1.0), (-0.5, 0.6), (0.0, -2.2), (1.5, 1.5), (-3.0, -3.1)]  # distances 4.12 .78 2.2 2.12 4.31
    vels = [(0.2, 0.1), (-0.7, 0.7), (0.0, -1.2), (1.0, 0.0), (0.4, -0.3)]
    people = torch.tensor([[[0.5 + dx, -1.0 + dy] for dx, dy in offsets],
                           [[0.0, 1.5], [9.0, 9.0], [9.0, 9.0], [9.0, 9.0], [9.0, 9.0]]])
    vel = torch.tensor([vels, [(0.0, 0.0)] + [(0.0, 0.0)] * 4])
    mask = torch.tensor([[True] * 5, [True, False, False, False, False]])
    raw = observe(pose, goal, torch.tensor([WEIGHTS, WEIGHTS]), people, vel, mask, torch.zeros(2, 36), K, RANGE)

    # row 0: the four nearest of five, in order 1 (0.78 m), 3 (2.12), 2 (2.2), 0 (4.12); 4 (4.31) is dropped
    assert raw[0, 0].item() == approx(wrap(math.atan2(-3.0, -3.5) - yaw))
    assert raw[0, 1].item() == approx(math.hypot(3.5, 3.0))
    slots = raw[0, 7:23].reshape(4, 4).tolist()
    for slot, i in zip(slots, (1, 3, 2, 0), strict=True):
        (dx, dy), (vx, vy) = offsets[i], vels[i]
        assert slot == approx([wrap(math.atan2(dy, dx) - yaw), math.hypot(dx, dy), math.hypot(vx, vy),
                               wrap(math.atan2(vy, vx) - yaw)]), i
    # row 1: one person 1.5 m straight left and standing, then padding
    assert raw[1, 0].item() == approx(-math.pi / 2)
    assert raw[1, 7:11].tolist() == approx([math.pi / 2, 1.5, 0.0, 0.0])
    assert raw[1, 11:23].tolist() == approx([0.0, 5.0, 0.0, 0.0] * 3)

    # fewer person slots than K: padded, not an error
    few = observe(pose[1:], goal[1:], torch.tensor([WEIGHTS]), people[1:, :1], vel[1:, :1], mask[1:, :1],
                  torch.zeros(1, 36), K, RANGE)
    assert few[0, 7:23].tolist() == approx([math.pi / 2, 1.5, 0.0, 0.0] + [0.0, 5.0, 0.0, 0.0] * 3)


def test_normalised_values_by_hand():
    low = torch.tensor([0.1, 0.1, 0.1, 0.5, 0.5])
    high = torch.tensor([1.5, 1.0, 1.0, 3.0, 3.0])
    people = [math.pi / 2, 1.0, 0.75, -math.pi / 4] + [0.0, 5.0, 0.0, 0.0] * 3
    lidar = [0.0, 0.75, 1.5, 3.0] + [3.0] * 32
    raw = torch.tensor([[-math.pi / 4, 5.0, *WEIGHTS, *people, *lidar],
                        [math.pi, 30.0, *low.tolist(), *people, *lidar]])
    n = normalise(raw, low, high, K, RANGE, lidar_range=3.0, goal_scale=20.0)
    assert n.shape == (2, 59)
    assert n[0, :2].tolist() == approx([-0.25, 5.0 / 20.0 * 2 - 1])  # -0.25, -0.5
    assert n[1, :2].tolist() == approx([1.0, 1.0])  # far goals saturate at 1
    assert n[0, 2:7].tolist() == approx([2 * (w - lo) / (hi - lo) - 1 for w, lo, hi in
                                         zip(WEIGHTS, low.tolist(), high.tolist(), strict=True)])
    assert n[1, 2:7].tolist() == approx([-1.0] * 5)
    # people: angle / pi, distance mapped [0, 5] -> [-1, 1], speed / 1.5, orientation / pi
    assert n[0, 7:11].tolist() == approx([0.5, -0.6, 0.5, -0.25])
    assert n[0, 11:15].tolist() == approx([0.0, 1.0, 0.0, 0.0])  # padding reads "far away"
    # LiDAR mapped [0, 3] -> [-1, 1]: touching -1, half range 0, nothing in range +1
    assert n[0, 23:27].tolist() == approx([-1.0, -0.5, 0.0, 1.0])
    assert n.abs().max().item() <= 1.0 + 1e-6


def test_env_observation_with_a_person_in_range_at_reset():
    """The env feeds the simulator's state to the observation: robot at (2, 5) facing +x in a 10 m room,
    goal (8, 7) on the left, a standing person at (4, 6) on the left 2.24 m away, the wall 2 m behind."""
    data = room_world(scenarios={"s": {"robot": {"start": [2.0, 5.0, 0.0], "goal": [8.0, 7.0]},
                                       "pedestrians": [{"start": [4.0, 6.0], "waypoints": [[4.0, 6.0]],
                                                        "behaviour": "static"}]}})
    sim = SimConfig()
    parts = EnvParts(world=parse_world(data), sim=sim, env=EnvConfig(batch_size=1), reward=RewardConfig(),
                     weights=WeightsConfig())
    env = SFWEnv(parts)
    td = env.reset()
    raw, norm = td["observation_raw"][0], td["observation"][0]
    assert raw[0].item() == approx(math.atan2(2.0, 6.0))  # positive: the goal is on the left
    assert raw[1].item() == approx(math.hypot(6.0, 2.0))
    assert raw[2:7].tolist() == approx([1.0, 0.6, 0.8, 2.0, 2.0])  # the initial (SFW) weights
    assert raw[7:11].tolist() == approx([math.atan2(1.0, 2.0), math.sqrt(5.0), 0.0, 0.0])
    assert raw[11:23].tolist() == approx([0.0, 5.0, 0.0, 0.0] * 3)
    lidar = raw[23:]
    assert lidar[0].item() == approx(2.0, abs=1e-3)  # sector 0 = [-180, -170) deg: the wall 2 m behind
    assert lidar[18].item() == approx(3.0)  # [0, 10) deg: the far wall is beyond the 3 m range
    # [20, 30) deg holds the person (bearing 26.6 deg): centre distance minus the person's radius
    assert lidar[20].item() == approx(math.sqrt(5.0) - 0.35, abs=0.01)
    # normalised: goal angle / pi, person distance to [-1, 1], LiDAR [0, 3] -> [-1, 1]
    assert norm[0].item() == approx(math.atan2(2.0, 6.0) / math.pi)
    assert norm[8].item() == approx(math.sqrt(5.0) / 5.0 * 2 - 1)
    assert norm[23].item() == approx(2.0 / 3.0 * 2 - 1, abs=1e-3)  # 1/3, not 2/3 as a [0, 1] scaling gives
    assert norm[23 + 18].item() == approx(1.0)


def test_range_edge_and_three_slots():
    # a person exactly 5 m away (3-4-5) is outside the range: "within 5 m" is strict, so the slot is padding.
    # With K = 3 slots the layout is 2 + 5 + 12 + sectors and normalisation follows it.
    pose = torch.tensor([[0.0, 0.0, 0.0]])
    people = torch.tensor([[[3.0, 4.0], [0.0, -2.0], [1.0, 0.0], [-3.0, 3.0]]])
    vel = torch.tensor([[[0.3, 0.0], [0.6, 0.0], [0.0, 0.0], [0.0, 0.9]]])
    mask = torch.ones(1, 4, dtype=torch.bool)
    sectors = torch.full((1, 36), 1.5)
    raw = observe(pose, torch.tensor([[0.0, 4.0]]), torch.tensor([WEIGHTS]), people, vel, mask, sectors, 3, RANGE)
    assert raw.shape == (1, 2 + 5 + 12 + 36)
    assert raw[0, 7:19].tolist() == approx([0.0, 1.0, 0.0, 0.0,  # 1 m ahead, standing: speed 0
                                            -math.pi / 2, 2.0, 0.6, 0.0,  # 2 m right, walking +x
                                            3 * math.pi / 4, math.sqrt(18), 0.9, math.pi / 2])  # back left, walking +y
    edge = observe(pose, torch.tensor([[0.0, 4.0]]), torch.tensor([WEIGHTS]), people[:, :1], vel[:, :1], mask[:, :1],
                   sectors, 3, RANGE)
    assert edge[0, 7:19].tolist() == approx([0.0, 5.0, 0.0, 0.0] * 3)
    low, high = torch.tensor([0.0] * 5), torch.tensor([4.0] * 5)
    n = normalise(raw, low, high, 3, RANGE, lidar_range=3.0, goal_scale=20.0)
    assert n.shape == raw.shape
    assert n[0, 7:19].tolist() == approx([0.0, -0.6, 0.0, 0.0, -0.5, -0.2, 0.4, 0.0,
                                          0.75, math.sqrt(18) / 5 * 2 - 1, 0.6, 0.5])
    assert n[0, 19:].tolist() == approx([0.0] * 36)


def test_standing_person_has_orientation_zero_whatever_the_robot_yaw():
    # robot facing 1 rad; a person 2 m ahead along that heading, standing: atan2(0, 0) - yaw would give -1 rad
    yaw = 1.0
    pose = torch.tensor([[0.0, 0.0, yaw]])
    people = torch.tensor([[[2 * math.cos(yaw), 2 * math.sin(yaw)], [0.0, -1.0]]])
    vel = torch.tensor([[[0.0, 0.0], [0.5, 0.0]]])  # the second walks +x: orientation -yaw in the robot frame
    raw = observe(pose, torch.tensor([[5.0, 5.0]]), torch.tensor([WEIGHTS]), people, vel,
                  torch.ones(1, 2, dtype=torch.bool), torch.zeros(1, 36), K, RANGE)
    assert raw[0, 7:11].tolist() == approx([wrap(-math.pi / 2 - yaw), 1.0, 0.5, -yaw])  # nearest: the walker
    assert raw[0, 11:15].tolist() == approx([0.0, 2.0, 0.0, 0.0], abs=1e-6)  # standing, dead ahead: orientation 0

