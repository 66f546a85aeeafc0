"""Benchmarks (not tests): ``python -m sfw_rl.bench {sim,planner,sac,train,all} [--device cpu|cuda]``.

Prints a table and one JSON object with the machine it ran on, so numbers in the README can be traced.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from collections.abc import Callable

import torch

from sfw_rl.sim.config import SimConfig
from sfw_rl.sim.simulator import Simulator
from sfw_rl.sim.world import PedestrianSpec, Randomisation, Scenario, load_world


def machine() -> dict:
    info = {"cpu": platform.processor() or platform.machine(), "cores": os.cpu_count(),
            "torch": torch.__version__, "threads": torch.get_num_threads(), "python": platform.python_version()}
    if torch.cuda.is_available():
        info["gpu"] = torch.cuda.get_device_name(0)
    return info


def crowd_scenario(people: int) -> Scenario:
    """The default world's corridor with ``people`` pedestrians walking back and forth along it."""
    peds = tuple(
        PedestrianSpec(start=(1.5 + 1.1 * i, 0.7 + 0.5 * (i % 3)), waypoints=((11.0 - 0.3 * i, 1.2), (1.0, 1.2)),
                       speed=0.5 + 0.05 * (i % 4))
        for i in range(people)
    )
    return Scenario("crowd", "bench crowd", (1.0, 1.2, 0.0), (11.0, 1.2), peds, Randomisation(), 1e9)


def timed(fn: Callable[[], None], min_time: float = 1.0, sync: Callable[[], None] = lambda: None) -> float:
    """Calls per second of ``fn``, after one warm-up call, over at least ``min_time`` seconds."""
    fn()
    sync()
    n, start = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        sync()
        elapsed = time.perf_counter() - start
        if elapsed >= min_time:
            return n / elapsed


def bench_sim(device: str = "cpu", batch_sizes=(1, 64, 1024), people=(8,), min_time: float = 1.0) -> list[dict]:
    world = load_world("default")
    sync = torch.cuda.synchronize if device.startswith("cuda") else (lambda: None)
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

            sps = timed(step, min_time, sync)
            scan_ps = timed(sim.scan, min_time / 2, sync)
            rows.append({"bench": "sim", "device": device, "batch": b, "people": p, "steps_per_s": sps,
                         "env_steps_per_s": sps * b, "real_time_factor": sps * b * cfg.dt,
                         "lidar_scans_per_s": scan_ps * b})
    return rows


def bench_planner(device: str = "cpu", batch_sizes=(1, 64, 256, 1024), people=(0, 4, 8, 16)) -> list[dict]:
    """Planner decisions/s against batch size and people count, and the scalar reference's rate."""
    from sfw_rl.planner import benchmark as planner_benchmark
    from sfw_rl.planner.config import PlannerConfig

    rows = []
    for pred in ("exact", "cheap"):
        for p in people:
            res = planner_benchmark.run(batch_sizes=batch_sizes, people=p, repeats=2, threads=None,
                                        cfg=PlannerConfig(prediction=pred), device=device,
                                        reference_decisions=2 if p <= 8 else 1)
            for b, r in res["batched"].items():
                rows.append({"bench": "planner", "device": device, "prediction": pred, "people": p, "batch": b,
                             "decisions_per_s": r, "reference_per_s": res["reference"], "ratio": res["ratio"][b]})
    return rows


def bench_sac(device: str = "cpu", batch_sizes=(256, 32), min_time: float = 2.0) -> list[dict]:
    """SAC gradient updates/s (actor, twin critics, alpha, target update) on a filled replay buffer."""
    from tensordict import TensorDict
    from torchrl.data import Bounded, LazyTensorStorage, TensorDictReplayBuffer

    from sfw_rl.agent.config import SACConfig
    from sfw_rl.agent.sac import make_actor, make_loss, make_qvalue

    rows = []
    for bs in batch_sizes:
        cfg = SACConfig(batch_size=bs)
        spec = Bounded(low=torch.tensor([0.1, 0.1, 0.1, 0.5, 0.5]), high=torch.tensor([1.5, 1.0, 1.0, 3.0, 3.0]),
                       shape=(5,), device=device)
        actor, qvalue = make_actor(59, spec, cfg).to(device), make_qvalue(59, 5, cfg).to(device)
        loss, target = make_loss(actor, qvalue, cfg)
        opt = torch.optim.Adam(loss.parameters(), lr=cfg.lr)
        n = 10_000
        data = TensorDict({"observation": torch.randn(n, 59), "action": spec.rand((n,)),
                           "next": {"observation": torch.randn(n, 59), "reward": torch.randn(n, 1),
                                    "done": torch.zeros(n, 1, dtype=torch.bool),
                                    "terminated": torch.zeros(n, 1, dtype=torch.bool)}}, batch_size=[n])
        buf = TensorDictReplayBuffer(storage=LazyTensorStorage(n), batch_size=bs)
        buf.extend(data)

        def update(buf=buf, loss=loss, opt=opt, target=target) -> None:
            out = loss(buf.sample().to(device))
            opt.zero_grad()
            (out["loss_actor"] + out["loss_qvalue"] + out["loss_alpha"]).backward()
            opt.step()
            target.step()

        rows.append({"bench": "sac", "device": device, "batch": bs, "updates_per_s": timed(update, min_time)})
    return rows


def peak_memory_mb() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _print(rows: list[dict]) -> None:
    if not rows:
        return
    keys = list(rows[0])
    print(" | ".join(keys))
    for r in rows:
        print(" | ".join(f"{r[k]:.1f}" if isinstance(r[k], float) else str(r[k]) for k in keys))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m sfw_rl.bench", description=__doc__)
    ap.add_argument("what", choices=["sim", "planner", "sac", "all"])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--min-time", type=float, default=1.0, help="seconds per measurement")
    args = ap.parse_args(argv)
    results: dict = {"machine": machine(), "results": []}
    if args.what in ("sim", "all"):
        people = (0, 4, 8, 16) if args.what == "all" else (8,)
        sizes = (1, 64, 256, 1024, 4096) if args.what == "all" else (1, 64, 1024)
        rows = bench_sim(args.device, batch_sizes=sizes, people=people, min_time=args.min_time)
        _print(rows)
        results["results"] += rows
    if args.what in ("planner", "all"):
        rows = bench_planner(args.device, people=(0, 4, 8, 16) if args.what == "all" else (8,))
        _print(rows)
        results["results"] += rows
    if args.what in ("sac", "all"):
        rows = bench_sac(args.device)
        _print(rows)
        results["results"] += rows
    results["peak_memory_mb"] = peak_memory_mb()
    print(json.dumps(results))


if __name__ == "__main__":
    main()
