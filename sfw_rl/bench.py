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


def bench_sac(device: str = "cpu", batch_sizes=(256, 32), min_time: float = 2.0,
              impls=("sacloss", "eager", "compile")) -> list[dict]:
    """SAC gradient updates/s (actor, twin critics, alpha, target update, sampling included) on a filled
    replay buffer: ``eager`` / ``compile`` = the training's update (``agent/sac.py``: tensor-only loss,
    ensemble critic, per-network clipping; ``agent.compile``), ``sacloss`` = TorchRL's ``SACLoss`` over a
    ``TensorDictReplayBuffer`` with one Adam and one clip over all parameters (the update before issue 16)."""
    import tempfile
    from pathlib import Path

    from tensordict import TensorDict
    from torch import nn
    from torchrl.data import Bounded, LazyTensorStorage, TensorDictReplayBuffer
    from torchrl.modules import MLP, ValueOperator
    from torchrl.objectives import SACLoss, SoftUpdate

    from sfw_rl.agent.config import AgentConfig
    from sfw_rl.agent.replay import MemmapReplay
    from sfw_rl.agent.sac import SAC, Learner, make_actor

    sync = torch.cuda.synchronize if device.startswith("cuda") else (lambda: None)
    spec = Bounded(low=torch.tensor([0.1, 0.1, 0.1, 0.5, 0.5]), high=torch.tensor([1.5, 1.0, 1.0, 3.0, 3.0]),
                   shape=(5,), device=device)
    n = 10_000
    data = {"observation": torch.randn(n, 59), "action": spec.rand((n,)).cpu(), "reward": torch.randn(n),
            "next_observation": torch.randn(n, 59), "terminated": torch.zeros(n, dtype=torch.bool),
            "discount": torch.full((n,), 0.99)}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for impl in impls:
            for bs in batch_sizes:
                cfg = AgentConfig(batch_size=bs, compile=impl == "compile")
                if impl == "sacloss":
                    actor = make_actor(59, spec, cfg).to(device)
                    qnet = MLP(in_features=64, out_features=1, num_cells=list(cfg.hidden), activation_class=nn.ReLU)
                    loss = SACLoss(actor_network=actor, qvalue_network=ValueOperator(qnet, ["observation", "action"]),
                                   num_qvalue_nets=2, loss_function="l2", delay_qvalue=True).to(device)
                    loss.make_value_estimator(gamma=cfg.gamma)
                    target = SoftUpdate(loss, tau=cfg.tau)
                    opt = torch.optim.Adam(loss.parameters(), lr=cfg.lr)
                    td = TensorDict({"observation": data["observation"], "action": data["action"],
                                     "next": {"observation": data["next_observation"],
                                              "reward": data["reward"][:, None],
                                              "done": data["terminated"][:, None],
                                              "terminated": data["terminated"][:, None]}}, batch_size=[n])
                    buf = TensorDictReplayBuffer(storage=LazyTensorStorage(n), batch_size=bs)
                    buf.extend(td)

                    def update(buf=buf, loss=loss, opt=opt, target=target) -> None:
                        out = loss(buf.sample().to(device))
                        opt.zero_grad()
                        (out["loss_actor"] + out["loss_qvalue"] + out["loss_alpha"]).backward()
                        torch.nn.utils.clip_grad_norm_(loss.parameters(), 10.0)
                        opt.step()
                        target.step()
                else:
                    learner = Learner(SAC(make_actor(59, spec, cfg), 59, 5, cfg).to(device), cfg, device)
                    buf = MemmapReplay(n, Path(tmp) / f"{impl}_{bs}", undo_rows=0)
                    buf.extend(data)

                    def update(buf=buf, learner=learner, bs=bs) -> None:
                        learner.step(buf.sample(bs, device))

                start = time.perf_counter()
                for _ in range(3):  # warm-up (and, compiled, the compilation)
                    update()
                warm = time.perf_counter() - start
                rate, cpu_rate = 0.0, 0.0
                for _ in range(3):  # best of 3; CPU-time rate too, which other work on the cores moves less
                    c0, t0, k = time.process_time(), time.perf_counter(), 0
                    while time.perf_counter() - t0 < min_time / 3:
                        update()
                        k += 1
                    sync()
                    rate = max(rate, k / (time.perf_counter() - t0))
                    cpu_rate = max(cpu_rate, k / max(time.process_time() - c0, 1e-9))
                rows.append({"bench": "sac", "device": device, "impl": impl, "batch": bs, "updates_per_s": rate,
                             "updates_per_cpu_s": cpu_rate, "warmup_s": warm, "threads": torch.get_num_threads()})
                print(f"sac {impl:8s} B={bs:4d}: {rate:7.1f} updates/s, {cpu_rate:7.1f} per CPU-second "
                      f"(warm-up {warm:.1f} s)", flush=True)
    return rows


def bench_train(device: str = "cpu", frames: int = 4096, overrides: tuple[str, ...] = (), ratio: float | None = None,
                project_frames: int = 0) -> list[dict]:
    """End-to-end training throughput of ``sac_default`` (collector workers, replay, SAC updates) over
    ``frames`` frames: frames/s and updates/s together, between the first batch that learns and the last
    (warm-up batches, which only collect, apart), and the whole wall time including start-up (worker spawn,
    compilation). ``ratio``: updates per collected frame (``agent.updates_per_batch`` = ratio x
    ``collector.frames_per_batch``; default: the experiment's). ``project_frames``: also time one held-out
    evaluation, the baseline and a checkpoint, and project the wall time of a run of that many frames
    (start-up + warm-up at its rate + learning frames at the learning rate + evaluations + checkpoints)."""
    import tempfile
    from pathlib import Path

    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from sfw_rl.config import register
    from sfw_rl.train import Trainer

    register()
    conf = Path(__file__).resolve().parent.parent / "conf"
    with initialize_config_dir(str(conf), version_base="1.3"):
        exp = OmegaConf.to_object(compose("train", overrides=["+experiment=sac_default", *overrides]))
    warm = min(exp.agent.warmup_frames, frames // 4)
    base = ["+experiment=sac_default", f"device={device}", f"collector.total_frames={frames}",
            f"agent.warmup_frames={warm}", f"evaluation.every_frames={10 * frames}",
            f"checkpoint_every_frames={10 * frames}", "evaluation.baseline=false", "logger=none"]
    if ratio is not None:
        base.append(f"agent.updates_per_batch={max(1, round(ratio * exp.collector.frames_per_batch))}")
    if not project_frames:  # evaluation left out: one step of one episode
        base += ["evaluation.runs=1", "evaluation.max_agent_steps=1",
                 "evaluation.episodes=[{world: paper_train, scenario: ep01}]"]
    with initialize_config_dir(str(conf), version_base="1.3"):
        dcfg = compose("train", overrides=[*base, *overrides])
    cfg = OmegaConf.to_object(dcfg)
    extra: dict = {}
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        trainer = Trainer(cfg, Path(tmp))
        summary = trainer.run()
        wall = time.perf_counter() - start
        if project_frames:
            t = time.perf_counter()
            trainer.evaluate()
            extra["eval_s"] = time.perf_counter() - t
            t = time.perf_counter()
            trainer.baseline()
            extra["baseline_s"] = time.perf_counter() - t
            t = time.perf_counter()
            trainer.save()
            extra["checkpoint_s"] = time.perf_counter() - t
    hist = [h for h in trainer.history if "train/elapsed_s" in h]
    learning = [h for h in hist if h["train/updates"] > 0]
    first, last = (learning[0], learning[-1]) if len(learning) > 1 else (hist[0], hist[-1])
    span = max(last["train/elapsed_s"] - first["train/elapsed_s"], 1e-9)
    fps = (last["frames"] - first["frames"]) / span
    ups = (last["train/updates"] - first["train/updates"]) / span
    warm_hist = [h for h in hist if h["train/updates"] == 0]
    warm_fps = ((warm_hist[-1]["frames"] - warm_hist[0]["frames"])
                / max(warm_hist[-1]["train/elapsed_s"] - warm_hist[0]["train/elapsed_s"], 1e-9)
                if len(warm_hist) > 1 else fps)
    row = {"bench": "train", "device": device, "collector": cfg.collector.kind, "env_batch": cfg.env.batch_size,
           "workers": cfg.collector.workers, "compile": cfg.planner.compile, "agent_compile": cfg.agent.compile,
           "prediction": cfg.planner.prediction, "frames": summary["frames"], "updates": summary["updates"],
           "ratio": cfg.agent.updates_per_batch / cfg.collector.frames_per_batch, "frames_per_s": fps,
           "updates_per_s": ups, "warmup_frames_per_s": warm_fps, "wall_s": wall,
           # set-up, first batch (worker spawn, compilation), final evaluation and checkpoint
           "startup_s": wall - hist[-1]["train/elapsed_s"] + hist[0]["train/elapsed_s"] - extra.get("eval_s", 0.0),
           "real_time_factor": fps * cfg.env.agent_period, **extra}
    if project_frames:
        w = exp.agent.warmup_frames
        evals = project_frames // exp.evaluation.every_frames + 1  # periodic + final
        ckpts = project_frames // exp.checkpoint_every_frames + 1
        projected = (row["startup_s"] + w / warm_fps + (project_frames - w) / fps + evals * extra["eval_s"]
                     + (extra["baseline_s"] if exp.evaluation.baseline else 0.0) + ckpts * extra["checkpoint_s"])
        row |= {"project_frames": project_frames, "projected_wall_s": projected,
                "projected_wall_min": projected / 60}
        print(f"train: {fps:.0f} frames/s and {ups:.0f} updates/s at ratio {row['ratio']:.3g}; "
              f"a {project_frames}-frame "
              f"run projects to {projected / 60:.1f} min ({evals} evaluations of {extra['eval_s']:.0f} s)", flush=True)
    return [row]


def bench_checkpoint(sizes=(100_000, 1_000_000), interval: int = 10_000, obs: int = 59) -> list[dict]:
    """Seconds to checkpoint the replay buffer at each fill (the ring full, so each checkpoint also writes its
    undo rows): ``memmap`` = the training's incremental buffer (``agent/replay.py``), ``dumps`` = a
    ``LazyTensorStorage`` buffer written whole with ``TensorDictReplayBuffer.dumps`` (before issue 16)."""
    import shutil
    import tempfile
    from pathlib import Path

    from tensordict import TensorDict
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

    from sfw_rl.agent.replay import MemmapReplay

    rows = []
    for n in sizes:
        with tempfile.TemporaryDirectory(dir=os.environ.get("SFW_BENCH_TMP")) as tmp:
            buf = MemmapReplay(n, Path(tmp) / "memmap", undo_rows=interval + 256)
            chunk = 50_000
            for i in range(0, n, chunk):
                m = min(chunk, n - i)
                buf.extend({"observation": torch.randn(m, obs), "action": torch.rand(m, 5), "reward": torch.randn(m),
                            "next_observation": torch.randn(m, obs), "terminated": torch.zeros(m, dtype=torch.bool),
                            "discount": torch.full((m,), 0.99)})
            buf.save("warm")  # the fill's own dirty pages reach the disk first
            buf.extend({k: v[:interval] for k, v in buf.sample(interval).items()})  # one interval of new rows
            start = time.perf_counter()
            buf.save("1")
            memmap_s = time.perf_counter() - start
            td = TensorDict({"observation": buf.data["observation"].clone(), "action": buf.data["action"].clone(),
                             "next": {"observation": buf.data["next_observation"].clone(),
                                      "reward": buf.data["reward"].clone()[:, None]}}, batch_size=[n])
            del buf
            old = TensorDictReplayBuffer(storage=LazyTensorStorage(n))
            old.extend(td)
            start = time.perf_counter()
            old.dumps(Path(tmp) / "dumps")
            dumps_s = time.perf_counter() - start
            shutil.rmtree(Path(tmp) / "dumps", ignore_errors=True)
        rows.append({"bench": "checkpoint", "transitions": n, "interval": interval, "memmap_s": memmap_s,
                     "dumps_s": dumps_s})
        print(f"checkpoint at {n} transitions: memmap {memmap_s:.2f} s, dumps {dumps_s:.2f} s", flush=True)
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
    ap.add_argument("what", choices=["sim", "planner", "sac", "train", "checkpoint", "all"])
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--min-time", type=float, default=1.0, help="seconds per measurement")
    ap.add_argument("--frames", type=int, default=4096, help="frames of the training benchmark")
    ap.add_argument("--override", nargs="*", default=[], help="Hydra overrides for the training benchmark")
    ap.add_argument("--ratio", type=float, default=None,
                    help="training benchmark: updates per collected frame (default: the experiment's)")
    ap.add_argument("--project", type=int, default=0,
                    help="training benchmark: project the wall time of a run of this many frames")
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
        rows = bench_train(args.device, args.frames, tuple(args.override), args.ratio, args.project)
        _print(rows)
        results["results"] += rows
    if args.what == "checkpoint":
        rows = bench_checkpoint()
        _print(rows)
        results["results"] += rows
    results["peak_memory_mb"] = peak_memory_mb()
    print(json.dumps(results))


if __name__ == "__main__":
    main()
