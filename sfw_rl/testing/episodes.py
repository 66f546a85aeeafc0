"""A synthetic :class:`~sfw_rl.record.episode.EpisodeRecord` for the recording tests and ``python -m sfw_rl.bench
record``: every field filled, no simulator needed."""

from __future__ import annotations

import numpy as np

from sfw_rl.record.episode import COST_NAMES, WEIGHT_NAMES, EpisodeRecord


def synthetic_episode(
    T: int = 50, P: int = 3, R: int = 360, C: int = 44, K: int = 10, seed: int = 0
) -> EpisodeRecord:
    """A deterministic, plausible-looking episode for tests and benchmarks (no simulator needed).

    The robot drives a gentle S-curve in a 12 m x 8 m room, people walk straight lines (the last slot
    only appears halfway through, to exercise the mask), a fifth of the candidates are rejected.
    """
    rng = np.random.default_rng(seed)
    dt = 0.1
    t = np.arange(T) * dt
    yaw = 0.4 * np.sin(t / 2.0)
    v = 0.5 + 0.1 * np.sin(t)
    w = 0.2 * np.cos(t / 2.0)  # d(yaw)/dt
    x = 1.0 + np.cumsum(v * np.cos(yaw) * dt)
    y = 4.0 + np.cumsum(v * np.sin(yaw) * dt)
    pose = np.stack([x, y, yaw], -1)

    p_start = rng.uniform([2.0, 1.0], [10.0, 7.0], size=(P, 2))
    p_vel = rng.uniform(-0.8, 0.8, size=(P, 2))
    people_pos = p_start + t[:, None, None] * p_vel
    people_mask = np.ones((T, P), dtype=bool)
    if P:
        people_mask[: T // 2, -1] = False

    angle_min, angle_inc, max_range = -np.pi, 2 * np.pi / R, 8.0
    angles = angle_min + angle_inc * np.arange(R)
    ranges = 3.0 + 1.5 * np.sin(3 * angles[None, :] + t[:, None]) + rng.uniform(0, 0.2, (T, R))
    ranges[:, ::7] = max_range  # no return

    # candidate arcs: C (v, w) pairs integrated K steps of 0.25 s from the current pose
    cv = np.linspace(0.1, 0.6, C)
    cw = np.resize(np.linspace(-1.5, 1.5, 11), C)
    tau = 0.25 * np.arange(1, K + 1)
    theta = yaw[:, None, None] + cw[None, :, None] * tau[None, None, :]
    step_xy = 0.25 * cv[None, :, None, None] * np.stack([np.cos(theta), np.sin(theta)], -1)
    candidates = pose[:, None, None, :2] + np.cumsum(step_xy, axis=2)
    costs = rng.uniform(0.0, 10.0, (T, C))
    costs[rng.random((T, C)) < 0.2] = np.inf

    weights = rng.uniform(0.1, 5.0, (T, len(WEIGHT_NAMES)))
    cost_terms = rng.uniform(0.0, 1.0, (T, len(COST_NAMES)))
    reward_terms = {f"r_{k}": rng.normal(0.0, 1.0, T) for k in ("d", "h", "v", "o", "s")}
    reward_terms["total"] = np.sum(list(reward_terms.values()), axis=0)

    walls = np.array([[0, 0, 12, 0], [12, 0, 12, 8], [12, 8, 0, 8], [0, 8, 0, 0], [6, 0, 6, 2.5]], float)
    goal = np.array([11.0, 4.0])
    path_s = np.linspace(0.0, 1.0, 20)[:, None]
    global_path = (1 - path_s) * pose[0, :2] + path_s * goal
    return EpisodeRecord(
        t=t,
        step=np.arange(T),
        robot_pose=pose,
        robot_vel=np.stack([v, w], -1),
        cmd=np.stack([v + 0.02, w], -1),
        people_pos=people_pos,
        people_vel=np.broadcast_to(p_vel, (T, P, 2)),
        people_mask=people_mask,
        people_radius=np.full(P, 0.35),
        lidar_ranges=ranges,
        lidar_angle_min=angle_min,
        lidar_angle_increment=angle_inc,
        lidar_max_range=max_range,
        weights=weights,
        cost_terms=cost_terms,
        candidates=candidates,
        candidate_costs=costs,
        waypoint=pose[:, :2] + 2.0 * np.stack([np.cos(yaw), np.sin(yaw)], -1),
        rewards=reward_terms,
        walls=walls,
        global_path=global_path,
        goal=goal,
        robot_radius=0.4,
        metrics={"success": 1.0, "time_to_goal": float(T * dt), "path_length": float(np.sum(v) * dt)},
        events=[(float(t[T // 2]), "collision with person 2"), (float(t[-1]), "goal reached")],
        meta={
            "config": {"planner": {"v_max": 0.6, "sim_time": 2.5}, "agent": {"algo": "sac", "lr": 3e-4}},
            "world": "synthetic",
            "scenario": "s_curve",
            "method": "sfw_sac",
            "seed": seed,
        },
    )
