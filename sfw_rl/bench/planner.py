"""Planner decisions/s per (prediction, compile) mode against batch size and people, next to the scalar
reference's rate."""

from __future__ import annotations

import time
from dataclasses import replace

import torch

from sfw_rl.bench.common import peak_memory_mb
from sfw_rl.bench.timing import best_seconds, device_sync
from sfw_rl.sim.world import load_world

PLANNER_MODES = (("exact", False), ("exact", True), ("cheap", False), ("cheap", True))


def bench_planner(device: str = "cpu", batch_sizes=(1, 64, 256, 1024, 4096), people=(0, 4, 8, 16),
                  modes=PLANNER_MODES, min_time: float = 1.0, mixed: bool = False,
                  group_rows: int | None = None) -> list[dict]:
    """Planner decisions/s against batch size and people count for each (prediction, compile) mode, the
    scalar reference's rate for the same mode and people count, and their ratio.

    One planner per mode, so a compiled mode compiles once (its graph has dynamic sizes); the first
    call of each (B, people) is a warm-up and not timed. Inputs: :func:`~sfw_rl.testing.planner_inputs.random_inputs`
    states of the default world with exactly ``people`` perceived pedestrians where they fit, or with
    ``mixed`` 0 to ``people`` per row (drawn; the reference then plans such states too), as an evaluation
    or a sweep over many worlds sees them. ``group_rows``: the planner's (None: the config's default).
    """
    from sfw_rl.planner.config import PlannerConfig
    from sfw_rl.planner.sfw import SFWPlanner
    from sfw_rl.sim.maps import build_world_tensors
    from sfw_rl.testing.planner_inputs import random_inputs
    from sfw_rl.testing.reference_planner import ScalarPlanner, scalar_states

    sync = device_sync(device)
    wt = build_world_tensors(load_world("default"), device)
    wt_host = build_world_tensors(load_world("default"), "cpu")
    reference: dict[tuple[str, int], float] = {}
    rows = []
    for pred, compiled in modes:
        cfg = PlannerConfig(prediction=pred, compile=compiled, device=device)
        if group_rows is not None:
            cfg = replace(cfg, group_rows=group_rows)
        planner = SFWPlanner(cfg, wt)
        for p in people:
            label = f"0-{p}" if mixed else p  # how many people a row perceives
            least = 0 if mixed else p
            if (pred, p) not in reference:
                ref = ScalarPlanner(cfg, wt_host)
                states = scalar_states(random_inputs(wt_host, 3, p, cfg, seed=1, min_people=least,
                                                     near_goal_fraction=0.0))
                t = time.perf_counter()
                for st in states:
                    ref.plan(st, list(cfg.weights))
                reference[(pred, p)] = len(states) / (time.perf_counter() - t)
            for b in batch_sizes:
                inp = random_inputs(wt, b, p, cfg, seed=b + p, min_people=least, near_goal_fraction=0.0)
                weights = planner.default_weights(b)

                def call(inp=inp, weights=weights, planner=planner) -> None:
                    planner.plan(inp, weights)

                rate = b / best_seconds(call, repeats=2, min_time=min_time, sync=sync)
                rows.append({"bench": "planner", "device": device, "prediction": pred, "compile": compiled,
                             "people": label, "batch": b, "group_rows": cfg.group_rows, "decisions_per_s": rate,
                             "real_time_factor": rate / cfg.rate_hz, "reference_per_s": reference[(pred, p)],
                             "ratio": rate / reference[(pred, p)], "peak_rss_mb": peak_memory_mb(),
                             **({"cuda_peak_mb": torch.cuda.max_memory_allocated() / 2**20}
                                if device.startswith("cuda") else {})})
                print(f"planner {pred:5s} compile={compiled!s:5s} people={label!s:>4} B={b:5d}: {rate:9.0f} "
                      "decisions/s", flush=True)
    return rows
