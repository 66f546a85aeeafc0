"""Episode metrics on hand-made trajectories whose answers are known in closed form."""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch
from torch import Tensor

from sfw_rl.results.metrics import (
    METRIC_KEYS,
    Trajectories,
    aggregate,
    compute_metrics,
    social_work_from_trajectories,
)
from sfw_rl.sim.sfm import SFMParams, robot_interaction

R_ROBOT = 0.35
R_PERSON = 0.35


def make_traj(
    xy: list[list[float]] | Tensor,
    yaw: list[float] | Tensor | None = None,
    v: list[float] | Tensor | None = None,
    w: list[float] | Tensor | None = None,
    people_xy: Tensor | None = None,
    people_mask: Tensor | None = None,
    goal: tuple[float, float] = (100.0, 100.0),
    dt: float = 0.5,
    time_limit: float = 1000.0,
    dtype: torch.dtype = torch.float32,
    radii: tuple[float, float] = (R_ROBOT, R_PERSON),
    **extra: Tensor,
) -> Trajectories:
    """One episode (N=1) of T steps; people_xy [T,P,2] (default: nobody); ``radii`` (robot, person)."""
    f = {"dtype": dtype}
    xy = torch.as_tensor(xy, **f)
    t = xy.shape[0]

    def series(x: list[float] | Tensor | None) -> Tensor:
        return torch.zeros(t, **f) if x is None else torch.as_tensor(x, **f)

    people_xy = torch.zeros(t, 0, 2, **f) if people_xy is None else torch.as_tensor(people_xy, **f)
    p = people_xy.shape[1]
    if people_mask is None:
        people_mask = torch.ones(t, p, dtype=torch.bool)
    pose = torch.cat([xy, series(yaw).unsqueeze(-1)], -1)
    return Trajectories(
        dt=dt,
        valid=torch.ones(1, t, dtype=torch.bool),
        robot_pose=pose.unsqueeze(0),
        robot_vel=torch.stack([series(v), series(w)], -1).unsqueeze(0),
        robot_radius=radii[0],
        people_pos=people_xy.unsqueeze(0),
        people_vel=torch.zeros(1, t, p, 2, **f),
        people_mask=people_mask.unsqueeze(0),
        people_radius=torch.full((1, p), radii[1], **f),
        goal=torch.tensor([goal], **f),
        goal_tolerance=0.2,
        time_limit=torch.tensor([time_limit], **f),
        **{k: val.unsqueeze(0) for k, val in extra.items()},
    )


def person_at_gaps(gaps: list[float] | Tensor) -> Tensor:
    """People positions [T,1,2] on the x axis so that the robot (at the origin) sees these gaps d_k."""
    x = torch.as_tensor(gaps, dtype=torch.float32) + R_ROBOT + R_PERSON
    return torch.stack([x, torch.zeros_like(x)], -1).unsqueeze(1)


def pad_steps(traj: Trajectories, length: int) -> Trajectories:
    """Pad the step axis with garbage (NaN) steps marked invalid, as a batch of uneven episodes has."""
    t = traj.valid.shape[1]
    changes = {}
    for f in dataclasses.fields(traj):
        x = getattr(traj, f.name)
        if isinstance(x, Tensor) and x.dim() >= 2 and x.shape[1] == t and f.name != "people_radius":
            fill = False if x.dtype == torch.bool else math.nan
            changes[f.name] = torch.cat([x, torch.full((1, length - t, *x.shape[2:]), fill)], 1)
    return dataclasses.replace(traj, **changes)


def stack(trajs: list[Trajectories]) -> Trajectories:
    """Batch episodes with the same T and P along the episode axis."""
    changes = {}
    for f in dataclasses.fields(trajs[0]):
        x = getattr(trajs[0], f.name)
        if isinstance(x, Tensor):
            changes[f.name] = torch.cat([getattr(tr, f.name) for tr in trajs])
    return dataclasses.replace(trajs[0], **changes)


def one(traj: Trajectories) -> dict[str, float]:
    return {k: val.item() for k, val in compute_metrics(traj).items()}


def test_straight_345_path() -> None:
    s = torch.linspace(0, 1, 11)
    traj = make_traj(torch.stack([3 * s, 4 * s], -1), yaw=[math.atan2(4, 3)] * 11, v=[1.0] * 11, dt=0.5)
    m = one(traj)
    assert set(m) == set(METRIC_KEYS)
    assert m["path_length"] == pytest.approx(5.0, abs=1e-5)
    assert m["avg_speed"] == pytest.approx(1.0)
    assert m["heading_change"] == pytest.approx(0.0)
    assert m["avg_acceleration"] == pytest.approx(0.0) and m["avg_jerk"] == pytest.approx(0.0)
    assert m["time_not_moving"] == 0.0


def test_square_loop_heading_change_is_two_pi() -> None:
    # rotate in place at each corner; yaws are stored wrapped, so the last corner jumps pi -> -pi/2
    xy = [[0, 0], [1, 0], [1, 0], [1, 1], [1, 1], [0, 1], [0, 1], [0, 0], [0, 0]]
    h = math.pi / 2
    m = one(make_traj(xy, yaw=[0, 0, h, h, 2 * h, 2 * h, -h, -h, 0]))
    assert m["heading_change"] == pytest.approx(2 * math.pi, abs=1e-5)
    assert m["path_length"] == pytest.approx(4.0)


def test_person_at_fixed_distance_is_all_social() -> None:
    m = one(make_traj([[0, 0]] * 8, people_xy=person_at_gaps([1.3] * 8)))
    assert m["proxemics_social"] == pytest.approx(100.0)
    assert m["proxemics_intimate"] == m["proxemics_personal"] == m["proxemics_public"] == 0.0
    assert m["min_dist_people"] == pytest.approx(1.3) and m["avg_dist_people"] == pytest.approx(1.3)
    assert m["person_collisions"] == 0.0


def test_person_approaching_linearly_band_percentages() -> None:
    gaps = [3.9 - 0.4 * k for k in range(10)]  # 3.9 public, 3.5..1.5 social, 1.1 0.7 personal, 0.3 intimate
    m = one(make_traj([[0, 0]] * 10, people_xy=person_at_gaps(gaps)))
    assert m["proxemics_public"] == pytest.approx(10.0)
    assert m["proxemics_social"] == pytest.approx(60.0)
    assert m["proxemics_personal"] == pytest.approx(20.0)
    assert m["proxemics_intimate"] == pytest.approx(10.0)
    assert m["min_dist_people"] == pytest.approx(0.3, abs=1e-5)
    assert m["avg_dist_people"] == pytest.approx(2.1, abs=1e-5)


def _gaps_exact(gaps: list[float]) -> Trajectories:
    """float64, zero radii: d_k equals each given gap exactly (|(g, 0)| == g), so band edges are hit exactly."""
    t = len(gaps)
    z = torch.zeros(1, t, dtype=torch.float64)
    people = torch.stack([torch.tensor(gaps, dtype=torch.float64), torch.zeros(t, dtype=torch.float64)], -1)
    return Trajectories(dt=0.5, valid=torch.ones(1, t, dtype=torch.bool),
                        robot_pose=torch.zeros(1, t, 3, dtype=torch.float64), robot_vel=torch.zeros(1, t, 2,
                        dtype=torch.float64), robot_radius=0.0, people_pos=people.view(1, t, 1, 2),
                        people_vel=torch.zeros(1, t, 1, 2, dtype=torch.float64),
                        people_mask=torch.ones(1, t, 1, dtype=torch.bool),
                        people_radius=torch.zeros(1, 1, dtype=torch.float64),
                        goal=torch.tensor([[100.0, 100.0]], dtype=torch.float64), goal_tolerance=0.2,
                        time_limit=torch.tensor([1000.0], dtype=torch.float64), social_work=z)


@pytest.mark.parametrize(("gap", "band"), [
    (0.0, "intimate"), (0.4499, "intimate"), (0.45, "personal"), (0.5, "personal"), (0.59, "personal"),
    (1.1999, "personal"), (1.2, "social"), (3.5999, "social"), (3.6, "public"), (10.0, "public"),
])
def test_proxemics_band_edges_belong_to_the_band_above(gap: float, band: str) -> None:
    # Hall's bands as HuNavSim: intimate [0, 0.45), personal [0.45, 1.2), social [1.2, 3.6), public [3.6, inf)
    m = one(_gaps_exact([gap]))
    for b in ("intimate", "personal", "social", "public"):
        assert m[f"proxemics_{b}"] == (100.0 if b == band else 0.0), (gap, b)


def test_proxemics_percentages_over_steps_at_the_edges() -> None:
    m = one(_gaps_exact([0.2, 0.45, 0.45, 1.2, 1.2, 1.2, 3.6, 3.6]))
    assert m["proxemics_intimate"] == pytest.approx(100 * 1 / 8)
    assert m["proxemics_personal"] == pytest.approx(100 * 2 / 8)
    assert m["proxemics_social"] == pytest.approx(100 * 3 / 8)
    assert m["proxemics_public"] == pytest.approx(100 * 2 / 8)
    assert m["min_dist_people"] == pytest.approx(0.2)
    assert m["avg_dist_people"] == pytest.approx((0.2 + 0.9 + 3.6 + 7.2) / 8)


def test_closest_of_several_people_and_absent_steps() -> None:
    # two people; the nearer one decides d_k; steps with nobody present are left out of the statistics
    people = torch.cat([person_at_gaps([2.0] * 4), person_at_gaps([0.8] * 4)], 1)
    mask = torch.tensor([[True, True], [True, False], [False, False], [False, False]])
    m = one(make_traj([[0, 0]] * 4, people_xy=people, people_mask=mask))
    assert m["min_dist_people"] == pytest.approx(0.8)
    assert m["avg_dist_people"] == pytest.approx(1.4)
    assert m["proxemics_personal"] == pytest.approx(50.0) and m["proxemics_social"] == pytest.approx(50.0)


def test_no_person_present_gives_nan_not_inf() -> None:
    nobody = torch.zeros(5, 1, dtype=torch.bool)
    for traj in (
        make_traj([[0, 0]] * 5),
        make_traj([[0, 0]] * 5, people_xy=person_at_gaps([0.0] * 5), people_mask=nobody),
    ):
        m = compute_metrics(traj)
        assert not any(torch.isinf(val).any() for val in m.values())
        for k in ("min_dist_people", "avg_dist_people", "proxemics_intimate", "proxemics_public"):
            assert math.isnan(m[k].item())
        assert m["person_collisions"].item() == 0.0


def test_contact_lasting_several_steps_is_one_event() -> None:
    m = one(make_traj([[0, 0]] * 6, people_xy=person_at_gaps([1.0, 0.01, -0.05, 0.01, 1.0, 1.0])))
    assert m["person_collisions"] == 1.0


def test_two_separate_contacts_are_two_events() -> None:
    m = one(make_traj([[0, 0]] * 5, people_xy=person_at_gaps([1.0, 0.01, 1.0, 0.0, 1.0])))
    assert m["person_collisions"] == 2.0
    # two people touched at once are two events, a contact at the first step counts
    both = torch.cat([person_at_gaps([0.0, 1.0]), person_at_gaps([0.01, 1.0])], 1)
    assert one(make_traj([[0, 0]] * 2, people_xy=both))["person_collisions"] == 2.0


def test_wall_collisions_are_events() -> None:
    flags = torch.tensor([False, True, True, False, True])
    assert one(make_traj([[0, 0]] * 5, wall_collision=flags))["wall_collisions"] == 2.0
    assert math.isnan(one(make_traj([[0, 0]] * 5))["wall_collisions"])


def _walk_to_goal(people_xy: Tensor | None = None, **kw: Tensor | float) -> Trajectories:
    # robot walks along x in 0.25 m steps (dt 0.5 s) for 11 steps, up to 2.5 m; the goal at 2.0 m is first
    # within the 0.2 m tolerance at step 8: arrival time 4.0 s, then it drives on for two more steps
    xs = torch.arange(11) * 0.25
    xy = torch.stack([xs, torch.zeros(11)], -1)
    return make_traj(xy, v=[0.5] * 11, people_xy=people_xy, goal=(2.0, 0.0), **kw)


def _wall_at(step: int) -> Tensor:
    flags = torch.zeros(11, dtype=torch.bool)
    flags[step] = True
    return flags


def test_success_and_time_to_goal() -> None:
    m = one(_walk_to_goal())
    assert m["success"] == 1.0 and m["time_to_goal"] == pytest.approx(4.0)
    late = one(_walk_to_goal(time_limit=3.5))
    assert late["success"] == 0.0 and late["time_to_goal"] == pytest.approx(4.0)
    never = one(dataclasses.replace(_walk_to_goal(), goal=torch.tensor([[9.0, 9.0]])))
    assert never["success"] == 0.0 and math.isnan(never["time_to_goal"])


def test_collision_before_arrival_fails() -> None:
    # a person stands beside the path, touching the robot when it passes x = 1.0 (step 4), before arrival
    person = torch.tensor([1.0, R_ROBOT + R_PERSON]).expand(11, 1, 2)
    m = one(_walk_to_goal(person))
    assert m["person_collisions"] == 1.0
    assert m["success"] == 0.0 and m["time_to_goal"] == pytest.approx(4.0)
    assert one(_walk_to_goal(wall_collision=_wall_at(3)))["success"] == 0.0
    assert one(_walk_to_goal(wall_collision=_wall_at(8)))["success"] == 0.0  # at the arrival step
    assert one(_walk_to_goal(wall_collision=_wall_at(10)))["success"] == 1.0  # after arrival


def test_outcome_overrides() -> None:
    assert one(_walk_to_goal(reached=torch.tensor(True), collided=torch.tensor(True)))["success"] == 0.0
    # a collision flag the sim did not count as ending the episode is overridden by its collided=False
    m = one(
        _walk_to_goal(wall_collision=_wall_at(3), reached=torch.tensor(True), collided=torch.tensor(False))
    )
    assert m["success"] == 1.0 and m["wall_collisions"] == 1.0
    # the simulator may use its own tolerance: reached without a step inside ours -> arrival = last step
    far = dataclasses.replace(
        _walk_to_goal(reached=torch.tensor(True), collided=torch.tensor(False)),
        goal=torch.tensor([[3.0, 0.0]]),
    )
    m = one(far)
    assert m["success"] == 1.0 and m["time_to_goal"] == pytest.approx(5.0)


def test_time_not_moving() -> None:
    v = [0.0, 0.0, 0.5, 0.005, 0.5, -0.005]
    w = [0.0, 0.1, 0.0, 0.01, 0.0, -0.015]
    m = one(make_traj([[0, 0]] * 6, v=v, w=w, dt=0.25))
    assert m["time_not_moving"] == pytest.approx(0.75)  # steps 0, 3, 5


def test_acceleration_and_jerk() -> None:
    dt = 0.1
    ramp = [0.1 + 0.2 * k * dt for k in range(12)]  # constant acceleration 0.2 m/s^2
    m = one(make_traj([[0, 0]] * 12, v=ramp, dt=dt))
    assert m["avg_acceleration"] == pytest.approx(0.2, abs=1e-4)
    assert m["avg_jerk"] == pytest.approx(0.0, abs=1e-3)
    step = one(make_traj([[0, 0]] * 4, v=[0.0, 0.0, 1.0, 1.0], dt=1.0))
    assert step["avg_acceleration"] == pytest.approx(1 / 3) and step["avg_jerk"] == pytest.approx(1.0)
    assert math.isnan(one(make_traj([[0, 0]] * 2))["avg_jerk"])


def _varied_episodes() -> list[Trajectories]:
    g = torch.Generator().manual_seed(0)
    trajs = []
    for t in (7, 12, 4):
        xy = torch.cumsum(torch.rand(t, 2, generator=g) * 0.3, 0)
        people = torch.rand(t, 3, 2, generator=g) * 10 - 4
        mask = torch.rand(t, 3, generator=g) > 0.3
        trajs.append(
            make_traj(
                xy,
                yaw=torch.rand(t, generator=g) * 6 - 3,
                v=torch.rand(t, generator=g) * (torch.rand(t, generator=g) > 0.3),
                w=(torch.rand(t, generator=g) - 0.5) * 0.1,
                people_xy=people,
                people_mask=mask,
                goal=tuple(xy[t // 2].tolist()),
                social_work=torch.rand(t, generator=g),
                wall_collision=torch.rand(t, generator=g) > 0.9,
            )
        )
    return trajs


def _assert_same(a: dict[str, Tensor], b: dict[str, Tensor]) -> None:
    assert a.keys() == b.keys()
    for k in a:
        torch.testing.assert_close(a[k], b[k], equal_nan=True, msg=k)


def test_padding_steps_are_ignored() -> None:
    for traj in _varied_episodes():
        ref = compute_metrics(traj)
        _assert_same(compute_metrics(pad_steps(traj, 15)), ref)
        # invalid steps in the middle too: garbage inserted after step 2 behaves as if never recorded
        padded = pad_steps(traj, 15)
        order = torch.cat(
            [torch.arange(2), torch.arange(traj.valid.shape[1], 15), torch.arange(2, traj.valid.shape[1])]
        )
        moved = dataclasses.replace(
            padded,
            **{
                f: getattr(padded, f)[:, order]
                for f in (
                    "valid",
                    "robot_pose",
                    "robot_vel",
                    "people_pos",
                    "people_vel",
                    "people_mask",
                    "social_work",
                    "wall_collision",
                )
            },
        )
        _assert_same(compute_metrics(moved), ref)


def test_batched_equals_per_episode() -> None:
    trajs = _varied_episodes()
    batch = compute_metrics(stack([pad_steps(tr, 12) for tr in trajs]))
    for i, tr in enumerate(trajs):
        _assert_same({k: val[i : i + 1] for k, val in batch.items()}, compute_metrics(tr))


def test_social_work_from_trajectories_matches_reference_vector() -> None:
    traj = make_traj([[0.0, 0.0]], yaw=[0.0], v=[0.5], people_xy=torch.tensor([[[2.0, 0.3]]]))
    traj = dataclasses.replace(traj, people_vel=torch.tensor([[[[-1.0, 0.0]]]]))
    points = torch.tensor([[0.0, 1.0], [1.0, 1.0]]).expand(1, 1, 2, 2)
    mask = torch.ones(1, 1, 2, dtype=torch.bool)
    params = SFMParams()
    work = social_work_from_trajectories(traj, points, mask, params)
    *_, direct = robot_interaction(
        torch.zeros(2),
        torch.tensor([0.5, 0.0]),
        R_ROBOT,
        torch.tensor([[2.0, 0.3]]),
        torch.tensor([[-1.0, 0.0]]),
        torch.tensor([True]),
        points[0, 0],
        None,
        params,
    )
    assert work.shape == (1, 1)
    assert work.item() == pytest.approx(1.60877, abs=1e-4)
    assert work.item() == pytest.approx(direct.item(), abs=1e-6)
    # heading pi/2 turns the same speed into a world velocity along +y: the result must differ
    turned = social_work_from_trajectories(
        dataclasses.replace(traj, robot_pose=torch.tensor([[[0, 0, math.pi / 2]]])), points, mask, params
    )
    assert abs(turned.item() - work.item()) > 1e-3
    m = one(dataclasses.replace(traj, social_work=work))
    assert m["sw_step"] == pytest.approx(1.60877, abs=1e-4)


def test_aggregate_success_only() -> None:
    metrics = {
        "success": torch.tensor([1.0, 0.0, 1.0]),
        "time_to_goal": torch.tensor([10.0, math.nan, 20.0]),
        "path_length": torch.tensor([5.0, 100.0, 7.0]),
        "min_dist_people": torch.tensor([1.0, 0.0, math.nan]),
    }
    agg = aggregate(metrics)
    assert agg["success"] == pytest.approx(2 / 3)
    assert agg["time_to_goal"] == pytest.approx(15.0) and agg["path_length"] == pytest.approx(6.0)
    assert agg["min_dist_people"] == pytest.approx(0.5)
    failed = aggregate({"success": torch.zeros(2), "path_length": torch.ones(2)})
    assert math.isnan(failed["path_length"]) and failed["success"] == 0.0


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_matches_cpu() -> None:
    traj = stack([pad_steps(tr, 12) for tr in _varied_episodes()])
    on_gpu = dataclasses.replace(
        traj,
        **{
            f.name: getattr(traj, f.name).cuda()
            for f in dataclasses.fields(traj)
            if isinstance(getattr(traj, f.name), Tensor)
        },
    )
    _assert_same({k: val.cpu() for k, val in compute_metrics(on_gpu).items()}, compute_metrics(traj))


def test_social_work_from_trajectories_in_a_turned_frame_with_masked_points_and_padding() -> None:
    # the reference case turned by +90 degrees: robot heading +y at 0.5 m/s, the person at (-0.3, 2) walking
    # -y, obstacle points (-1, 0) and (-1, 1). Forces are frame-free, so the work is the reference's 1.60877.
    # A masked-out point right next to the robot must not count; the second step is padding (0).
    t = 2
    traj = make_traj([[0.0, 0.0]] * t, yaw=[math.pi / 2] * t, v=[0.5] * t,
                     people_xy=torch.tensor([[[-0.3, 2.0]]] * t))
    traj = dataclasses.replace(traj, people_vel=torch.tensor([[[[0.0, -1.0]]] * t]),
                               valid=torch.tensor([[True, False]]))
    points = torch.tensor([[-1.0, 0.0], [-1.0, 1.0], [0.0, 0.45]]).expand(1, t, 3, 2)
    mask = torch.tensor([True, True, False]).expand(1, t, 3)
    work = social_work_from_trajectories(traj, points, mask, SFMParams())
    assert work.shape == (1, 2)
    assert work[0, 0].item() == pytest.approx(1.60877, abs=1e-4)
    assert work[0, 1].item() == 0.0


def test_aggregate_averages_in_double_precision() -> None:
    # float32 per-episode values; the mean is taken in float64 (a float32 mean is off by ~1e-8 here)
    values = torch.tensor([0.1, 0.2, 0.7, 1e4, 3.3], dtype=torch.float32)
    want = sum(float(v) for v in values) / 5
    got = aggregate({"success": torch.ones(5), "path_length": values}, success_only_keys=())["path_length"]
    assert got == want or abs(got - want) < 1e-12


@pytest.mark.parametrize(("change", "message"), [
    ({"valid": torch.ones(4, dtype=torch.bool)}, r"Trajectories.valid: expected \[N,T\], got \(4,\)"),
    ({"goal": torch.zeros(2)}, r"Trajectories.goal: expected shape \(1, 2\), got \(2,\)"),
    ({"people_pos": torch.zeros(1, 4, 2)}, r"Trajectories.people_pos: expected shape \(1, 4, -1, 2\), got \(1, 4, 2\)"),
    ({"social_work": torch.zeros(1, 3)}, r"Trajectories.social_work: expected shape \(1, 4\), got \(1, 3\)"),
    ({"dt": 0.0}, r"Trajectories.dt: must be > 0, got 0.0"),
    ({"dt": -0.5}, r"Trajectories.dt: must be > 0, got -0.5"),
])
def test_trajectories_refuse_wrong_shapes_naming_the_field(change, message) -> None:
    traj = make_traj([[0.0, 0.0]] * 4, people_xy=person_at_gaps([1.0] * 4))
    fields = {f.name: getattr(traj, f.name) for f in dataclasses.fields(traj)}
    with pytest.raises(ValueError, match=message):
        Trajectories(**(fields | change))


# ------------------------------------------------------------------ exact edges and dtypes (float64, zero radii)


EXACT = {"dtype": torch.float64, "radii": (0.0, 0.0)}  # float64, zero radii: edge values compare exactly


def test_stopped_thresholds_are_strict() -> None:
    # not moving: |v| < 0.01 and |w| < 0.02; exactly at a threshold counts as moving
    v = [0.0, 0.01, 0.0, 0.009, 0.0]
    w = [0.0, 0.0, 0.02, 0.019, -0.02]
    m = one(make_traj([[0, 0]] * 5, v=v, w=w, dt=0.5, **EXACT))
    assert m["time_not_moving"] == pytest.approx(2 * 0.5)  # steps 0 and 3


def test_contact_below_two_centimetres_only() -> None:
    people = torch.tensor([[[0.02, 0.0]], [[0.019, 0.0]], [[0.5, 0.0]], [[0.02, 0.0]]], dtype=torch.float64)
    m = one(make_traj([[0, 0]] * 4, people_xy=people, **EXACT))
    assert m["person_collisions"] == 1.0  # step 1 only: a gap of exactly 0.02 m is no contact


def test_goal_tolerance_and_time_limit_are_inclusive() -> None:
    # the robot reaches a goal exactly 0.2 m (the tolerance) away at step 4 = 2.0 s = the time limit
    xy = [[-1.0, 0.0], [-0.7, 0.0], [-0.5, 0.0], [-0.3, 0.0], [0.0, 0.0]]
    traj = make_traj(xy, goal=(0.2, 0.0), dt=0.5, time_limit=2.0, **EXACT)
    m = one(traj)
    assert m["success"] == 1.0 and m["time_to_goal"] == 2.0
    late = one(dataclasses.replace(traj, time_limit=torch.tensor([1.999], dtype=torch.float64)))
    assert late["success"] == 0.0 and late["time_to_goal"] == 2.0


def test_jerk_divides_by_dt() -> None:
    # v 0, 0, 1, 1 at dt = 0.5: accelerations 0, 2, 0 m/s^2, jerks 4, -4 m/s^3
    m = one(make_traj([[0, 0]] * 4, v=[0.0, 0.0, 1.0, 1.0], dt=0.5))
    assert m["avg_acceleration"] == pytest.approx(2 / 3) and m["avg_jerk"] == pytest.approx(4.0)


def test_every_metric_has_the_trajectories_dtype_and_nan_per_episode() -> None:
    # float64 trajectories with float32 social work and bool wall flags: every metric comes back float64;
    # one episode sees a person, the other nobody (its distance metrics are NaN, the first one's are not)
    one_ep = {"people_xy": person_at_gaps([1.0] * 3), "dtype": torch.float64,
              "social_work": torch.zeros(3, dtype=torch.float32), "wall_collision": torch.zeros(3, dtype=torch.bool)}
    traj = stack([make_traj([[0, 0]] * 3, **one_ep),
                  make_traj([[0, 0]] * 3, people_mask=torch.zeros(3, 1, dtype=torch.bool), **one_ep)])
    m = compute_metrics(traj)
    for k in METRIC_KEYS:
        assert m[k].dtype == torch.float64, k
    assert m["min_dist_people"][0].item() == pytest.approx(1.0) and math.isnan(m["min_dist_people"][1].item())
    assert math.isnan(m["time_to_goal"][0].item())


def test_undefined_metrics_have_the_trajectories_dtype_too() -> None:
    m = compute_metrics(make_traj([[0, 0]] * 3, dtype=torch.float64))  # no social work, no wall flags: NaN
    assert m["sw_step"].dtype == m["wall_collisions"].dtype == torch.float64
    assert math.isnan(m["sw_step"].item()) and math.isnan(m["wall_collisions"].item())


def test_long_episodes_with_scattered_padding_keep_the_step_order() -> None:
    # 60 steps, a third of them padding in no pattern: the recorded steps must keep their order (a stable
    # sort), so a robot moving monotonically along x has path length = last x - first x (any reordering is longer)
    t = 60
    keep = torch.rand(t, generator=torch.Generator().manual_seed(5)) > 0.33
    x = [0.01 * k * k for k in range(t)]
    traj = make_traj([[xi, 0.0] for xi in x], dtype=torch.float64)
    traj = dataclasses.replace(traj, valid=keep.unsqueeze(0))
    kept = [xi for xi, k in zip(x, keep.tolist(), strict=True) if k]
    m = one(traj)
    assert m["path_length"] == pytest.approx(kept[-1] - kept[0], abs=1e-9)


def test_recoveries_count_recorded_steps_only() -> None:
    # recovery started at steps 1, 3 and 4; step 4 is padding: 2 recoveries. Without the record: 0.
    traj = make_traj([[0, 0]] * 5, dtype=torch.float64)
    flags = torch.tensor([[False, True, False, True, True]])
    traj = dataclasses.replace(stack([traj, traj]), recovery=torch.cat([flags, torch.zeros_like(flags)]),
                               valid=torch.tensor([[True, True, True, True, False], [True] * 5]))
    m = compute_metrics(traj)
    assert m["recoveries"].tolist() == [2.0, 0.0] and m["recoveries"].dtype == torch.float64
    assert one(make_traj([[0, 0]] * 3))["recoveries"] == 0.0
