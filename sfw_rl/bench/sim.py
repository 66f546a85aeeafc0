"""Simulator throughput: steps/s of a batch of the default world's corridor crowd, and LiDAR scans/s."""

from __future__ import annotations

import torch

from sfw_rl.bench.timing import calls_per_second, device_sync
from sfw_rl.sim.config import SimConfig
from sfw_rl.sim.simulator import Simulator
from sfw_rl.sim.world import PedestrianSpec, Randomisation, Scenario, load_world


def crowd_scenario(people: int) -> Scenario:
    """The default world's corridor with ``people`` pedestrians walking back and forth along it."""
    peds = tuple(
        PedestrianSpec(start=(1.5 + 1.1 * i, 0.7 + 0.5 * (i % 3)), waypoints=((11.0 - 0.3 * i, 1.2), (1.0, 1.2)),
                       speed=0.5 + 0.05 * (i % 4))
        for i in range(people)
    )
    return Scenario("crowd", "bench crowd", (1.0, 1.2, 0.0), (11.0, 1.2), peds, Randomisation(), 1e9)


def bench_sim(device: str = "cpu", batch_sizes=(1, 64, 1024), people=(8,), min_time: float = 1.0) -> list[dict]:
    world = load_world("default")
    sync = device_sync(device)
    rows = []
    for p in people:
        for b in batch_sizes:
            cfg = SimConfig(device=device)
            sim = Simulator(world, cfg, batch_size=b, scenarios=[crowd_scenario(p)])
            sim.reset()
            cmd = torch.tensor([[0.3, 0.05]], device=device).expand(b, 2)

            def step(sim: Simulator = sim, cmd: torch.Tensor = cmd) -> None:
                sim.step(cmd)
                sim.state.collided_person[:] = False  # keep every row active
                sim.state.collided_wall[:] = False

            sps = calls_per_second(step, min_time, sync)
            scan_ps = calls_per_second(sim.scan, min_time / 2, sync)
            rows.append({"bench": "sim", "device": device, "batch": b, "people": p, "steps_per_s": sps,
                         "env_steps_per_s": sps * b, "real_time_factor": sps * b * cfg.dt,
                         "lidar_scans_per_s": scan_ps * b})
    return rows
