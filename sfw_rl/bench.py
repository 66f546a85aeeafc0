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


PLANNER_MODES = (("exact", False), ("exact", True), ("cheap", False), ("cheap", True))


def bench_planner(device: str = "cpu", batch_sizes=(1, 64, 256, 1024, 4096), people=(0, 4, 8, 16),
                  modes=PLANNER_MODES, min_time: float = 1.0) -> list[dict]:
    """Planner decisions/s against batch size and people count for each (prediction, compile) mode, the
    scalar reference's rate for the same mode and people count, and their ratio.

    One planner per mode, so a compiled mode compiles once (its graph has dynamic sizes); the first
    call of each (B, people) is a warm-up and not timed. Inputs: :func:`random_inputs` states of the
    default world with exactly ``people`` perceived pedestrians where they fit.
    """
    from sfw_rl.planner.benchmark import _time, random_inputs
    from sfw_rl.planner.config import PlannerConfig
    from sfw_rl.planner.reference import ScalarPlanner, scalar_states
    from sfw_rl.planner.sfw import SFWPlanner
    from sfw_rl.sim.maps import build_world_tensors

    sync = torch.cuda.synchronize if device.startswith("cuda") else (lambda: None)
    wt = build_world_tensors(load_world("default"), device)
    wt_host = build_world_tensors(load_world("default"), "cpu")
    reference: dict[tuple[str, int], float] = {}
    rows = []
    for pred, compiled in modes:
        cfg = PlannerConfig(prediction=pred, compile=compiled, device=device)
        planner = SFWPlanner(cfg, wt)
        for p in people:
            if (pred, p) not in reference:
                ref = ScalarPlanner(cfg, wt_host)
                states = scalar_states(random_inputs(wt_host, 3, p, cfg, seed=1, min_people=p,
                                                     near_goal_fraction=0.0))
                t = time.perf_counter()
                for st in states:
                    ref.plan(st, list(cfg.weights))
                reference[(pred, p)] = len(states) / (time.perf_counter() - t)
            for b in batch_sizes:
                inp = random_inputs(wt, b, p, cfg, seed=b + p, min_people=p, near_goal_fraction=0.0)
                weights = planner.default_weights(b)

                def call(inp=inp, weights=weights, planner=planner) -> None:
                    planner.plan(inp, weights)
                    sync()

                rate = b / _time(call, repeats=2, min_seconds=min_time)
                rows.append({"bench": "planner", "device": device, "prediction": pred, "compile": compiled,
                             "people": p, "batch": b, "decisions_per_s": rate,
                             "real_time_factor": rate / cfg.rate_hz, "reference_per_s": reference[(pred, p)],
                             "ratio": rate / reference[(pred, p)], "peak_rss_mb": peak_memory_mb(),
                             **({"cuda_peak_mb": torch.cuda.max_memory_allocated() / 2**20}
                                if device.startswith("cuda") else {})})
                print(f"planner {pred:5s} compile={compiled!s:5s} people={p:2d} B={b:5d}: {rate:9.0f} decisions/s",
                      flush=True)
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


def bench_train(device: str = "cpu", frames: int = 4096, overrides: tuple[str, ...] = ()) -> list[dict]:
    """End-to-end training throughput of ``sac_default`` (collector workers, replay, SAC updates) over
    ``frames`` frames: steady frames/s between the first and the last batch, and the whole wall time
    including start-up (worker spawn, compilation). Held-out evaluation is left out."""
    import tempfile
    from pathlib import Path

    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from sfw_rl.config import register
    from sfw_rl.train import Trainer

    register()
    conf = Path(__file__).resolve().parent.parent / "conf"
    base = ["+experiment=sac_default", f"device={device}", f"collector.total_frames={frames}",
            "agent.warmup_frames=512", f"evaluation.every_frames={10 * frames}",
            f"checkpoint_every_frames={10 * frames}",
            "evaluation.baseline=false", "evaluation.runs=1", "evaluation.max_agent_steps=1",
            "evaluation.episodes=[{world: paper_train, scenario: ep01}]", "logger=none"]
    with initialize_config_dir(str(conf), version_base="1.3"):
        dcfg = compose("train", overrides=[*base, *overrides])
    cfg = OmegaConf.to_object(dcfg)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        trainer = Trainer(cfg, Path(tmp))
        summary = trainer.run()
        wall = time.perf_counter() - start
    hist = [h for h in trainer.history if "train/elapsed_s" in h]
    first, last = hist[0], hist[-1]
    steady = (last["frames"] - first["frames"]) / max(last["train/elapsed_s"] - first["train/elapsed_s"], 1e-9)
    return [{"bench": "train", "device": device, "collector": cfg.collector.kind, "env_batch": cfg.env.batch_size,
             "compile": cfg.planner.compile, "prediction": cfg.planner.prediction, "frames": summary["frames"],
             "updates": summary["updates"], "frames_per_s": steady, "wall_s": wall,
             "real_time_factor": steady * cfg.env.agent_period}]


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
    ap.add_argument("what", choices=["sim", "planner", "sac", "train", "all"])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--min-time", type=float, default=1.0, help="seconds per measurement")
    ap.add_argument("--frames", type=int, default=4096, help="frames of the training benchmark")
    ap.add_argument("--override", nargs="*", default=[], help="Hydra overrides for the training benchmark")
    ap.add_argument("--batch", type=int, nargs="+", default=None,
                    help="batch sizes (default: 1 64 256 1024 4096 for all, fewer for sim/planner alone)")
    ap.add_argument("--people", type=int, nargs="+", default=None,
                    help="pedestrian counts (default: 0 4 8 16 for all, 8 for sim/planner alone)")
    args = ap.parse_args(argv)
    everything = args.what == "all"
    sizes = tuple(args.batch or ((1, 64, 256, 1024, 4096) if everything else (1, 64, 1024)))
    people = tuple(args.people or ((0, 4, 8, 16) if everything else (8,)))
    results: dict = {"machine": machine(), "results": []}
    if args.what in ("sim", "all"):
        rows = bench_sim(args.device, batch_sizes=sizes, people=people, min_time=args.min_time)
        _print(rows)
        results["results"] += rows
    if args.what in ("planner", "all"):
        rows = bench_planner(args.device, batch_sizes=sizes, people=people, min_time=args.min_time)
        _print(rows)
        results["results"] += rows
    if args.what in ("sac", "all"):
        rows = bench_sac(args.device)
        _print(rows)
        results["results"] += rows
    if args.what in ("train", "all"):
        rows = bench_train(args.device, args.frames, tuple(args.override))
        _print(rows)
        results["results"] += rows
    results["peak_memory_mb"] = peak_memory_mb()
    print(json.dumps(results))


if __name__ == "__main__":
    main()
