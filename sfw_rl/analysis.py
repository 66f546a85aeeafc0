"""What a trained policy does: the weights it sets against the situation it sees.

    python -m sfw_rl.analysis <run folder or checkpoint> [--scenario validation] [--out docs/img/analysis.png]

Runs the policy deterministically on a scenario set (default: the validation set; never tune on the test
episodes), then bins every planner cycle by the distance to the closest person and by how long the robot
has stood still, and reports the mean of each weight per bin (a Markdown table on stdout, a figure).
A policy that adapts shows weights that change across the bins; one that learned a new fixed set shows
flat lines away from its starting weights.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from hydra import compose, initialize_config_dir  # noqa: E402
from hydra.errors import HydraException  # noqa: E402
from omegaconf import OmegaConf  # noqa: E402

from sfw_rl.config import user_message  # noqa: E402
from sfw_rl.constants import WEIGHT_NAMES  # noqa: E402
from sfw_rl.envs.trace import EpisodeTrace  # noqa: E402
from sfw_rl.results.plots import png_path  # noqa: E402
from sfw_rl.runs.checkpoint import CheckpointError  # noqa: E402

CONF = Path(__file__).resolve().parents[1] / "conf"
DIST_BINS = (0.0, 1.0, 1.5, 2.0, 3.0, 5.0, float("inf"))  # m to the closest person (inf: nobody in range)
STALL_BINS = (0.0, 0.05, 1.5, 5.0, float("inf"))  # s stood still


def cycle_features(trace: EpisodeTrace) -> dict[str, np.ndarray]:
    """Per planner cycle of every row (flattened over the valid, active ones): the 5 weights, the distance
    to the closest person (inf if none) and the env's own stall clock (``SFWEnv.stalled``, as the policy
    saw it)."""
    rel = trace.people_pos - trace.pose[..., None, :2]
    d = torch.linalg.vector_norm(rel, dim=-1)
    d = torch.where(trace.people_mask, d, torch.full_like(d, float("inf")))
    closest = d.amin(-1) if d.shape[-1] else torch.full_like(trace.stalled, float("inf"))
    keep = trace.valid & trace.active
    return {"weights": trace.weights[keep].cpu().numpy(), "closest": closest[keep].cpu().numpy(),
            "stalled": trace.stalled[keep].cpu().numpy()}


def binned(values: np.ndarray, key: np.ndarray, edges: tuple[float, ...]) -> list[tuple[str, int, np.ndarray]]:
    """(bin label, cycles in it, mean of ``values`` [N,5] in it) for each bin ``[edges[i], edges[i+1])``."""
    out = []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (key >= lo) & (key < hi) if np.isfinite(hi) else (key >= lo)
        label = f">= {lo:g}" if not np.isfinite(hi) else f"{lo:g}-{hi:g}"
        out.append((label, int(sel.sum()), values[sel].mean(0) if sel.any() else np.full(values.shape[1], np.nan)))
    return out


def analyse(checkpoint: str, scenario: str = "validation", runs: int = 1) -> dict:
    from sfw_rl.evaluate import adopt_policy_observation, evaluate_world
    from sfw_rl.runs.policy_io import load_policy_and_config
    from sfw_rl.worlds.generator import resolve_scenarios

    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        dcfg = compose("evaluate", overrides=[f"scenario={scenario}", "methods=[sfw_sac]", f"runs={runs}",
                                              "plots=false"])
    cfg = OmegaConf.to_object(dcfg)
    cfg.checkpoint = checkpoint
    cfg.validate()
    torch.set_num_threads(max(cfg.threads, 1))
    policy, trained = load_policy_and_config(checkpoint)
    adopt_policy_observation(cfg, trained, quiet=True)
    feats = []
    for world, scenarios in resolve_scenarios(cfg.scenario, cfg.sim.robot.radius):
        res = evaluate_world(cfg, world, scenarios, [policy])
        feats.append(cycle_features(res.batch.trace))
        success = float(res.batch.success.float().mean())
    cat = {k: np.concatenate([f[k] for f in feats]) for k in feats[0]}
    return {"closest": binned(cat["weights"], cat["closest"], DIST_BINS),
            "stalled": binned(cat["weights"], cat["stalled"], STALL_BINS),
            "initial": list(cfg.weights.initial), "low": list(cfg.weights.low), "high": list(cfg.weights.high),
            "cycles": len(cat["closest"]), "success": success, "overall": cat["weights"].mean(0)}


def markdown(result: dict) -> str:
    head = "| bin | cycles | " + " | ".join(f"w_{n[0] if n != 'costmap' else 'o'}" for n in WEIGHT_NAMES) + " |"
    lines = [f"Initial (and range centre) weights: {result['initial']}; mean over all {result['cycles']} "
             f"cycles: {[round(float(x), 2) for x in result['overall']]}", ""]
    for title, key in (("closest person [m]", "closest"), ("stood still [s]", "stalled")):
        lines += [f"**By {title}**", "", head, "|---|---|" + "---|" * 5]
        lines += [f"| {label} | {n} | " + " | ".join(f"{x:.2f}" for x in w) + " |" for label, n, w in result[key]]
        lines.append("")
    return "\n".join(lines)


def figure(result: dict, out: Path) -> None:
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    span = np.array(result["high"]) - np.array(result["low"])
    for ax, key, title in ((axes[0], "closest", "distance to the closest person [m]"),
                           (axes[1], "stalled", "time stood still [s]")):
        labels = [b[0] for b in result[key]]
        w = np.array([b[2] for b in result[key]])  # [bins,5]
        x = np.arange(len(labels))
        for j, name in enumerate(WEIGHT_NAMES):  # each weight as a fraction of its range
            ax.plot(x, (w[:, j] - result["low"][j]) / span[j], marker="o", label=name)
            ax.axhline((result["initial"][j] - result["low"][j]) / span[j], color=f"C{j}", ls=":", lw=0.8)
        ax.set_xticks(x, labels)
        ax.set_xlabel(title)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("weight (0 = low, 1 = high of its range)")
    axes[1].legend(fontsize=8)
    fig.suptitle("Mean weight per situation (dotted: the initial weights)", fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sfw_rl.analysis", description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoint", help="training run folder, checkpoints/ folder or .pt file")
    ap.add_argument("--scenario", default="validation", help="scenario group (default: the validation set)")
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--out", default="analysis.png", help="the PNG, or a folder to put analysis.png in")
    args = ap.parse_args(argv)
    args.out = png_path(args.out, "analysis.png")
    try:
        result = analyse(args.checkpoint, args.scenario, args.runs)
    except HydraException as e:  # compose() runs outside hydra.main, so no Hydra handler prints it
        print(f"analysis: --scenario {args.scenario}: {user_message(e)}", file=sys.stderr)
        return 2
    except (CheckpointError, ValueError, KeyError) as e:
        print(f"analysis: {user_message(e)}", file=sys.stderr)
        return 2
    print(markdown(result))
    figure(result, args.out)
    print(f"success on the set: {100 * result['success']:.1f}%; plot: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
