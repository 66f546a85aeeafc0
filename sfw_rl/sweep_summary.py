"""Rank the jobs of a sweep: ``python -m sfw_rl.sweep_summary <multirun folder>``.

An *evaluation* sweep is how the ``static_best`` weights were found: sweep ``planner.weights`` on the
training world's hand-made scenarios (never the test episodes), then take the job with the highest
success rate (ties: shorter time to goal). Its table lists the weights and ends with the winner as an
override for ``static_best=[...]``.

A *training* sweep (``python -m sfw_rl.train -m ... reward.c_s=1.0,2.5,5.0``) is ranked by each job's
final held-out evaluation (``eval/success``, ties ``eval/return``: the validation set, which is what
selection may use), beside the static-weight baseline of the same evaluation. Where the jobs differ in a
``reward.*`` setting their returns are on different scales (a smaller penalty always returns more), so ties
are broken by time to goal instead. Its table names each job by the overrides that differ between the jobs.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import yaml

# overrides every job of a sweep shares by construction, left out of a training job's name
_SHARED_PREFIXES = ("+experiment=", "experiment=", "hydra/launcher=", "hydra.launcher.", "hydra.")


def _time(value: float | None) -> float:
    """A time to goal for ranking: undefined (no successful run) ranks last."""
    return math.inf if math.isnan(_number(value)) else float(value)


def _read(summary: Path) -> dict | None:
    """The summary of a finished job, or None (with a line on stderr) when it cannot be read."""
    try:
        data = json.loads(summary.read_text())
    except (OSError, ValueError) as e:
        print(f"{summary}: skipped, not readable JSON ({type(e).__name__})", file=sys.stderr)
        return None
    return data if isinstance(data, dict) else None


def rank(sweep_dir: Path) -> list[dict]:
    """The evaluation jobs under ``sweep_dir``, best first (success, then time to goal)."""
    return _rank_all(sweep_dir)[0]


def _rank_all(sweep_dir: Path) -> tuple[list[dict], list[dict]]:
    evals, trainings = [], []
    for summary in sorted(sweep_dir.rglob("summary.json")):
        hydra_dir = summary.parent / ".hydra"
        if not (hydra_dir / "config.yaml").exists():
            continue
        data = _read(summary)
        if not data:
            continue
        if isinstance(data.get("average"), dict) and data["average"]:
            cfg = yaml.safe_load((hydra_dir / "config.yaml").read_text()) or {}
            method, row = next(iter(data["average"].items()))
            evals.append({"folder": str(summary.parent), "weights": cfg.get("planner", {}).get("weights"),
                          "method": method, "success": row["success"], "time": _time(row["time_to_goal"])})
        elif "eval/success" in data:
            overrides_file = hydra_dir / "overrides.yaml"
            overrides = yaml.safe_load(overrides_file.read_text()) if overrides_file.exists() else []
            own = dict(str(o).lstrip("+").split("=", 1) for o in overrides or []  # +key / ++key: the key
                       if "=" in str(o) and not str(o).lstrip("+").startswith(_SHARED_PREFIXES))
            trainings.append({"folder": str(summary.parent), "overrides": own,
                              "success": 100.0 * _number(data.get("eval/success")),
                              "return": _number(data.get("eval/return")),
                              "time": _time(data.get("eval/time_to_goal")),
                              "baseline": 100.0 * _number(data.get("baseline_sfw/success")),
                              "frames": data.get("frames")})
    evals.sort(key=lambda j: (-j["success"], j["time"]))
    trainings.sort(key=training_rank(trainings))
    return evals, trainings


def training_rank(jobs: list[dict]):
    """The sort key of training jobs, best first: success, then return, or time to goal where the jobs differ
    in a reward setting; two jobs with equal keys tie."""
    if reward_swept(jobs):
        return lambda j: (-_key(j["success"]), j["time"])
    return lambda j: (-_key(j["success"]), -_key(j["return"]))


def reward_swept(jobs: list[dict]) -> bool:
    """Whether the training jobs differ in a reward setting (their returns are then not comparable)."""
    return any(k == "reward" or k.startswith("reward.") for k in swept_overrides(jobs)) if len(jobs) > 1 else False


def _number(value: float | None) -> float:
    return math.nan if value is None else float(value)


def _fmt(value: float, digits: int) -> str:
    return "-" if math.isnan(value) else f"{value:.{digits}f}"


def _key(value: float) -> float:
    return -math.inf if math.isnan(value) else value


def swept_overrides(jobs: list[dict]) -> list[str]:
    """The overrides' keys whose values differ between the jobs (all of a lone job's own), in order."""
    keys = list(dict.fromkeys(k for j in jobs for k in j["overrides"]))
    if len(jobs) == 1:
        return keys
    return [k for k in keys if len({j["overrides"].get(k) for j in jobs}) > 1]


def _print_training(jobs: list[dict]) -> None:
    keys = swept_overrides(jobs)

    def name(job: dict) -> str:
        own = job["overrides"]
        return " ".join(f"{k}={own[k]}" for k in keys if k in own) or Path(job["folder"]).name

    by_time = reward_swept(jobs)
    print("| job | eval success % | eval return | eval time to goal s | static SFW success % | frames |\n"
          "|---|---|---|---|---|---|")
    for j in jobs:
        time = j["time"] if math.isfinite(j["time"]) else math.nan
        print(f"| {name(j)} | {_fmt(j['success'], 1)} | {_fmt(j['return'], 2)} | {_fmt(time, 1)} | "
              f"{_fmt(j['baseline'], 1)} | {j['frames']} |")
    if by_time:
        print("\n(ties on success broken by time to goal: the jobs differ in reward settings, so their returns are "
              "on different scales)")
    key = training_rank(jobs)
    tied = [j for j in jobs if key(j) == key(jobs[0])]
    if len(tied) > 1:
        print(f"\nno best (validation): {len(tied)} jobs tie at {_fmt(jobs[0]['success'], 1)}% success"
              f"{'' if by_time else ' and the same return'}; evaluate them on more episodes")
    else:
        print(f"\nbest (validation): {name(jobs[0])}  ({jobs[0]['folder']})")


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1 or not Path(args[0]).is_dir():
        print("usage: python -m sfw_rl.sweep_summary <multirun folder>", file=sys.stderr)
        return 2
    evals, trainings = _rank_all(Path(args[0]))
    if not evals and not trainings:
        print(f"{args[0]}: no finished evaluation or training jobs (summary.json) found", file=sys.stderr)
        return 2
    if evals:
        print("| weights [d, h, v, o, s] | success % | time s |\n|---|---|---|")
        for j in evals:
            print(f"| {j['weights']} | {j['success']:.1f} | {j['time']:.1f} |")
        best = evals[0]["weights"]
        print(f"\nbest: static_best=[{','.join(str(w) for w in best)}]")
    if trainings:
        if evals:
            print()
        _print_training(trainings)
    return 0


if __name__ == "__main__":
    sys.exit(main())
