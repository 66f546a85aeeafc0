"""Benchmarks (not tests): ``python -m sfw_rl.bench {sim,planner,sac,train,checkpoint,record,all} [--device cpu|cuda]``.

Prints a table and one JSON object with the machine it ran on, so numbers in the README can be traced.
``record`` (per-step cost of writing MCAP / Rerun; ``record --eval``: how much slower an evaluation gets
when it records) and ``checkpoint`` are not part of ``all``.
"""

from __future__ import annotations

import argparse
import json
import sys

from sfw_rl.bench.common import machine, peak_memory_mb, print_table


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m sfw_rl.bench", description=__doc__)
    ap.add_argument("what", choices=["sim", "planner", "sac", "train", "checkpoint", "record", "all"])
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
    ap.add_argument("--mixed-people", action="store_true",
                    help="planner benchmark: each row perceives 0 to --people pedestrians (drawn) instead of exactly")
    ap.add_argument("--group-rows", type=int, default=None,
                    help="planner benchmark: the planner's group_rows (default: the config's; 0 = one group)")
    ap.add_argument("--steps", type=int, default=500, help="recording benchmark: steps of the synthetic episode")
    ap.add_argument("--eval", action="store_true",
                    help="recording benchmark: time a whole evaluation rollout with and without recording instead")
    args = ap.parse_args(argv)
    everything = args.what == "all"
    sizes = tuple(args.batch or ((1, 64, 256, 1024, 4096) if everything else (1, 64, 1024)))
    people = tuple(args.people or ((0, 4, 8, 16) if everything else (8,)))
    results: dict = {"machine": machine(), "results": []}

    def report(rows: list[dict]) -> None:
        print_table(rows)
        results["results"] += rows

    if args.what in ("sim", "all"):
        from sfw_rl.bench.sim import bench_sim

        report(bench_sim(args.device, batch_sizes=sizes, people=people, min_time=args.min_time))
    if args.what in ("planner", "all"):
        from sfw_rl.bench.planner import bench_planner

        report(bench_planner(args.device, batch_sizes=sizes, people=people, min_time=args.min_time,
                             mixed=args.mixed_people, group_rows=args.group_rows))
    if args.what in ("sac", "all"):
        from sfw_rl.bench.sac import bench_sac

        report(bench_sac(args.device))
    if args.what in ("train", "all"):
        from hydra.errors import HydraException

        from sfw_rl.bench.train import bench_train
        from sfw_rl.config import user_message

        try:
            report(bench_train(args.device, args.frames, tuple(args.override), args.ratio, args.project))
        except (HydraException, ValueError, KeyError) as e:  # a bad --override: one line, as the training app
            print(f"bench train: --override: {user_message(e)}", file=sys.stderr)
            sys.exit(2)
    if args.what == "checkpoint":
        from sfw_rl.bench.checkpoint import bench_checkpoint

        report(bench_checkpoint())
    if args.what == "record":  # imported here: it loads rerun, which no other slice needs
        from sfw_rl.bench import record

        if args.eval:
            report([{"bench": "record_eval", **record.run_eval_overhead()}])
        else:
            report([{"bench": "record", **record.run(args.steps)}])
    results["peak_memory_mb"] = peak_memory_mb()
    print(json.dumps(results))


if __name__ == "__main__":
    main()
