"""Rank the jobs of an evaluation sweep: ``python -m sfw_rl.sweep_summary <multirun folder>``.

Used to find the ``static_best`` weights: sweep ``planner.weights`` on the training world's hand-made
scenarios (never the test episodes), then take the job with the highest success rate (ties: shorter time
to goal). Prints a table and the winning weights as an override for ``static_best=[...]``.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import yaml


def rank(sweep_dir: Path) -> list[dict]:
    jobs = []
    for summary in sorted(sweep_dir.rglob("summary.json")):
        cfg_file = summary.parent / ".hydra" / "config.yaml"
        if not cfg_file.exists():
            continue
        cfg = yaml.safe_load(cfg_file.read_text())
        avg = json.loads(summary.read_text())["average"]
        method, row = next(iter(avg.items()))
        time_s = row["time_to_goal"]
        jobs.append({"folder": str(summary.parent), "weights": cfg["planner"]["weights"], "method": method,
                     "success": row["success"], "time": math.inf if time_s is None or time_s != time_s else time_s})
    return sorted(jobs, key=lambda j: (-j["success"], j["time"]))


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1 or not Path(args[0]).is_dir():
        print("usage: python -m sfw_rl.sweep_summary <multirun folder>", file=sys.stderr)
        return 2
    jobs = rank(Path(args[0]))
    if not jobs:
        print(f"{args[0]}: no finished evaluation jobs (summary.json) found", file=sys.stderr)
        return 2
    print("| weights [d, h, v, o, s] | success % | time s |\n|---|---|---|")
    for j in jobs:
        print(f"| {j['weights']} | {j['success']:.1f} | {j['time']:.1f} |")
    best = jobs[0]["weights"]
    print(f"\nbest: static_best=[{','.join(str(w) for w in best)}]")
    return 0


if __name__ == "__main__":
    sys.exit(main())
