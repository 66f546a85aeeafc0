"""Learning curves of training runs: validation success against frames, one line per seed, with the static
baseline each run measured on the same episodes.

    python -m sfw_rl.curves outputs/sac_default/<run> [<run> ...] --out docs/img/learning_curve.png

Reads each run's latest checkpoint (its ``history``, whatever logger the run used) and ``summary.json``
(the baseline); a run without them is refused with its path.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from sfw_rl.results.plots import png_path  # noqa: E402
from sfw_rl.runs.checkpoint import CheckpointError, load_checkpoint  # noqa: E402

RATES = ("success", "collision")  # history values in [0, 1], plotted as percentages


def is_rate(key: str) -> bool:
    """Whether ``key`` (``eval/success``, ``eval/return``, ...) is a rate, plotted in % (others as they are)."""
    return key.split("/")[-1] in RATES


def run_curve(run: Path, key: str = "eval/success") -> tuple[np.ndarray, np.ndarray, float | None]:
    """(frames, values of ``key``, the run's baseline value or None) of one training run folder."""
    folder = run / "checkpoints"
    if not folder.is_dir():
        raise CheckpointError(f"{run}: not a training run folder (no checkpoints/)")
    state = load_checkpoint(folder)
    if "history" not in state:  # e.g. latest.pt replaced by an actor-only best.pt
        raise CheckpointError(f"{state['_path']}: holds no evaluation history (not a trainer checkpoint)")
    history = json.loads(state["history"])
    # the final evaluation can repeat the last in-loop one at the same frame count: keep one per frame count
    points = sorted({h["frames"]: h[key] for h in history if key in h}.items())
    if not points:
        keys = sorted({k for h in history for k in h if k != "frames"})
        why = f"it has {', '.join(keys)}" if keys else "no evaluation ran"
        raise CheckpointError(f"{run}: its history has no {key!r} ({why})")
    frames, values = (np.array(v, dtype=float) for v in zip(*points, strict=True))
    baseline = None
    summary = run / "summary.json"
    if summary.is_file():  # the static weights' line; a damaged summary.json costs only that line
        name = key.replace("eval/", "baseline_sfw/")
        try:
            value = json.loads(summary.read_text()).get(name)
        except (ValueError, UnicodeDecodeError, AttributeError):  # JSONDecodeError is a ValueError
            value = "unreadable"
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            baseline = float(value)
        elif value is not None:
            print(f"curves: {summary}: {name} is not a number ({str(value)[:40]}); plotted without the baseline",
                  file=sys.stderr)
    return frames, values, baseline


def plot_curves(runs: list[Path], out: Path, key: str = "eval/success", labels: list[str] | None = None) -> dict:
    """Plot every run's curve (and the mean over runs when they share frames) to ``out``; returns the data."""
    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    scale = 100.0 if is_rate(key) else 1.0
    data, colors = {}, {}
    for i, run in enumerate(runs):
        frames, values, baseline = run_curve(run, key)
        name = labels[i] if labels else run.parent.name + "/" + run.name
        (line,) = ax.plot(frames, scale * values, marker="o", lw=1, alpha=0.7, label=name)
        colors[name] = line.get_color()
        data[name] = {"frames": frames.tolist(), "values": values.tolist(), "baseline": baseline}
    shared = [d["frames"] for d in data.values()]
    if len(data) > 1 and all(f == shared[0] for f in shared):
        mean = scale * np.mean([d["values"] for d in data.values()], axis=0)
        ax.plot(shared[0], mean, color="k", lw=2.5, label=f"mean of {len(data)}")
    bases = {name: d["baseline"] for name, d in data.items() if d["baseline"] is not None}
    if bases and max(bases.values()) - min(bases.values()) <= 1e-9 * max(1.0, *map(abs, bases.values())):
        # the same static baseline for every run (the same episodes and rewards): one line
        ax.axhline(scale * next(iter(bases.values())), color="tab:red", ls="--", label="static weights (baseline)")
    else:  # runs measured on other episodes or rewards (a sweep over reward terms): each its own line
        for name, value in bases.items():
            ax.axhline(scale * value, color=colors[name], ls="--", lw=1, label=f"{name}: static weights")
    ax.set_xlabel("frames (agent steps)")
    ax.set_ylabel(f"{key.split('/')[-1]}{' %' if is_rate(key) else ''} (validation)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return data


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sfw_rl.curves", description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="training run folders")
    ap.add_argument("--out", default="learning_curve.png", help="the PNG, or a folder to put learning_curve.png in")
    ap.add_argument("--key", default="eval/success", help="history key to plot: eval/success (default), eval/return, "
                    "eval/collision, train/reward, ... (rates in %%, the rest as logged)")
    ap.add_argument("--labels", nargs="*", help="one legend label per run")
    args = ap.parse_args(argv)
    args.out = png_path(args.out, "learning_curve.png")
    if args.labels and len(args.labels) != len(args.runs):
        ap.error(f"--labels: {len(args.labels)} labels for {len(args.runs)} runs")
    try:
        data = plot_curves(args.runs, args.out, args.key, args.labels)
    except CheckpointError as e:
        print(f"curves: {e}", file=sys.stderr)
        return 2
    for name, d in data.items():
        print(f"{name}: " + ", ".join(f"{int(f)}: {v:.3f}" for f, v in zip(d["frames"], d["values"], strict=True))
              + (f" (baseline {d['baseline']:.3f})" if d["baseline"] is not None else ""))
    print(f"plot: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
