"""Evaluation report: the paper-style table (Markdown + CSV), per-run CSV, proxemics chart, trajectory plots."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

import torch

from sfw_rl.results.metrics import PROXEMICS_BANDS, json_safe
from sfw_rl.results.paired import episode_differences, paired_differences, seed_differences
from sfw_rl.results.stats import bootstrap_ci, no_event_bound, seed_episode_interval, stratified_bootstrap_ci

if TYPE_CHECKING:
    from sfw_rl.evaluate import EvaluateConfig, WorldResult

# (metric key, column title, scale, success-only like the paper's table)
COLUMNS = (
    ("success", "Success %", 100.0, False),
    ("collision", "Collision %", 100.0, False),
    ("timeout", "Time-out %", 100.0, False),
    ("time_to_goal", "Time [s]", 1.0, True),
    ("path_length", "PL [m]", 1.0, True),
    ("avg_speed", "v_avg [m/s]", 1.0, True),
    ("sw_step", "SW_step", 1.0, True),
    *((f"proxemics_{b}", f"{b} %", 1.0, False) for b in PROXEMICS_BANDS),
    ("person_collisions", "person coll.", 1.0, False),
    ("min_dist_people", "min dist [m]", 1.0, False),
)


# the columns a paired difference is reported for: those defined for every run (success-only ones would
# pair a run with a failed one), and of them the table.md shows these
PAIRED_COLUMNS = tuple((key, title, scale) for key, title, scale, success_only in COLUMNS if not success_only)
PAIRED_SHOWN = ("success", "collision", "timeout", "proxemics_intimate", "person_collisions")
# the outcome rates: each run is 0 or 1, so a rate with no event (or only events) has an exact bound
OUTCOME_KEYS = ("success", "collision", "timeout")
OUTCOME_TITLES = tuple(title for key, title, _, _ in COLUMNS if key in OUTCOME_KEYS)

ORACLE_NOTE = ("", "oracle_static is an upper bound, not a method: each episode gets the weight set of a fixed grid "
                   "that did best on that episode (sfw_rl/baselines.py).")


def seed_rows(averages: list[dict], table: list[dict], titles: list[str]) -> list[dict]:
    """One row per method evaluated with several policies (``sfw_sac@0``, ``sfw_sac@1``, ...): the mean over
    seeds of each seed's average row, with the 95% interval over seeds and episodes
    (:func:`seed_episode_interval`, from each seed's per-episode cells in ``table``). A seed with no defined
    cell in a column (e.g. no successful run, for a success-only metric) is left out of that column; the
    row keeps how many seeds each column averages (``"<title> seeds"``) so the table can say so."""
    by_base: dict[str, list[dict]] = {}
    for a in averages:
        base, at, k = a["method"].partition("@")
        if at and k.isdigit():
            by_base.setdefault(base, []).append(a)
    cells: dict[str, list[dict]] = {}
    for t in table:
        cells.setdefault(t["method"], []).append(t)
    out = []
    for base, rows in by_base.items():
        if len(rows) < 2:
            continue
        row = {"episode": "average", "method": f"{base} ({len(rows)} seeds)", "runs": sum(r["runs"] for r in rows),
               "seeds": len(rows)}
        for k in titles:
            per_seed = [[t[k] for t in cells[r["method"]]] for r in rows]
            row[f"{k} seeds"] = sum(any(not math.isnan(v) for v in seed) for seed in per_seed)
            m, lo, hi = seed_episode_interval(per_seed)
            # the bound counts the episodes, not every run of every seed: runs cluster within an episode
            # (one that always fails fails in every seed), and the row speaks of other episodes
            exact = (_no_event_interval([v / 100.0 for seed in per_seed for v in seed], len(per_seed[0]), 100.0)
                     if k in OUTCOME_TITLES else None)
            if exact is not None:
                lo, hi = exact
            elif k.endswith(" %"):  # a rate: the interval is cut at what a rate can be
                lo, hi = max(lo, 0.0), min(hi, 100.0)
            row[k], row[f"{k} CI"] = m, (lo, hi)
        out.append(row)
    return out


def _no_event_interval(rates: list[float], runs: int, scale: float) -> tuple[float, float] | None:
    """The exact interval, scaled, of an outcome that never (every rate 0) or always (every rate 1) happened
    in ``runs`` runs; None when the rates differ (the bootstrap's interval stands)."""
    if not rates or any(v != rates[0] for v in rates) or rates[0] not in (0.0, 1.0):
        return None
    bound = scale * no_event_bound(runs)
    return (0.0, bound) if rates[0] == 0.0 else (scale - bound, scale)


def _ci_cell(row: dict, k: str) -> str:
    """An average row's cell: mean [interval]."""
    return f"{_fmt(row[k])} [{_fmt(row[k + ' CI'][0])}, {_fmt(row[k + ' CI'][1])}]"


def _seed_cell(row: dict, k: str) -> str:
    """A seed row's cell: mean [interval], and how many seeds it averages when fewer than the row names."""
    n = row[f"{k} seeds"]
    return _ci_cell(row, k) if n == row["seeds"] else f"{_ci_cell(row, k)} ({n} of {row['seeds']} seeds)"


def _fmt(x: float, digits: int = 2) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def _cell(values: torch.Tensor, success: torch.Tensor, scale: float, success_only: bool) -> float:
    v = values.double()
    if success_only:
        v = v[success]
    v = v[~torch.isnan(v)]
    return float(v.mean() * scale) if v.numel() else float("nan")


def run_rows(results: list[WorldResult]) -> list[dict]:
    """One dict per run (the rows of runs.csv): world, episode, method, run, the three outcomes, every metric."""
    rows: list[dict] = []
    for res in results:
        m = {k: v.detach().cpu() for k, v in res.metrics.items()}
        for i, (name, method, run) in enumerate(zip(res.names, res.methods, res.runs, strict=True)):
            rows.append({"world": res.world, "episode": name, "method": method, "run": run,
                         "success": bool(res.batch.success[i]), "collision": bool(res.batch.collision[i]),
                         "timeout": bool(res.batch.timeout[i]),
                         **{k: float(v[i]) for k, v in m.items() if k != "success"}})
    return rows


def write_report(cfg: EvaluateConfig, results: list[WorldResult], out_dir: Path, elapsed: float) -> dict:
    """The report of an evaluation: :func:`write_tables` over its runs, plus the plots (``cfg.plots``)."""
    return write_tables(cfg, run_rows(results), out_dir, elapsed, results)


def write_tables(cfg: EvaluateConfig, rows: list[dict], out_dir: Path, elapsed: float,
                 results: list[WorldResult] | None = None, extra: dict | None = None) -> dict:
    """runs.csv, table.csv, table.md and summary.json from the runs ``rows`` (:func:`run_rows`; also what
    ``python -m sfw_rl.tables`` reads back from runs.csv); the plots too when ``results`` are given.
    ``extra``: more top-level entries for summary.json (where merged runs came from)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    with open(out_dir / "runs.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)

    methods = list(dict.fromkeys(r["method"] for r in rows))
    # an episode is a (world, name) pair: the same name in two worlds is two episodes, shown as world/name
    episode_keys = list(dict.fromkeys((r["world"], r["episode"]) for r in rows))
    names = [name for _, name in episode_keys]
    label = {(w, n): (n if names.count(n) == 1 else f"{w}/{n}") for w, n in episode_keys}
    episodes = [label[k] for k in episode_keys]
    episode_of = {id(r): label[(r["world"], r["episode"])] for r in rows}
    table: list[dict] = []
    for ep in episodes:
        for me in methods:
            sel = [r for r in rows if episode_of[id(r)] == ep and r["method"] == me]
            succ = torch.tensor([r["success"] for r in sel], dtype=torch.bool)
            entry = {"episode": ep, "method": me, "runs": len(sel)}
            for key, title, scale, so in COLUMNS:
                vals = torch.tensor([float(r[key]) for r in sel])
                entry[title] = _cell(vals, succ, scale, so)
            table.append(entry)
    averages: list[dict] = []
    # the average row's interval: runs resampled within each episode (the spread between runs of these
    # episodes); with one run per episode that interval has zero width, so the episodes are resampled
    one_run = cfg.runs == 1
    interval_note = ("Average rows: 95% bootstrap interval with the episodes resampled (one run each: the spread "
                     "over scenarios)." if one_run else "Average rows: 95% bootstrap interval with the runs "
                     "resampled within each episode (the spread between runs of these episodes; widened by "
                     "sqrt(n/(n-1)) for n runs).")
    interval_note += (" A success, collision or time-out rate with no event (or only events) gets the exact "
                      "Clopper-Pearson bound instead of the bootstrap's zero width.")
    for me in methods:
        sel = [r for r in rows if r["method"] == me]
        avg = {"episode": "average", "method": me, "runs": len(sel)}
        for key, title, scale, so in COLUMNS:
            # the mean of the per-episode cells, with runs resampled within each episode for the interval
            groups = []
            for ep in episodes:
                ep_runs = [r for r in sel if episode_of[id(r)] == ep]
                vals = torch.tensor([float(r[key]) for r in ep_runs],
                                    dtype=torch.float64)
                if so:
                    vals = vals[torch.tensor([r["success"] for r in ep_runs], dtype=torch.bool)]
                groups.append(vals * scale)
            if one_run:  # nothing to resample within an episode: resample the episodes instead
                means = [float(g.mean()) for g in groups if g.numel()]
                mean, lo, hi = bootstrap_ci(means, n_boot=cfg.n_boot, seed=cfg.seed)
            else:
                mean, lo, hi = stratified_bootstrap_ci(groups, n_boot=cfg.n_boot, seed=cfg.seed)
            exact = _no_event_interval([float(r[key]) for r in sel], len(sel), scale) if key in OUTCOME_KEYS else None
            if exact is not None:
                lo, hi = exact
            elif title.endswith(" %"):  # a rate: the (widened) resamples can pass what a rate can be
                lo, hi = max(lo, 0.0), min(hi, 100.0)
            avg[title] = mean
            avg[f"{title} CI"] = (lo, hi)
        averages.append(avg)

    titles = [c[1] for c in COLUMNS]
    seeds = seed_rows(averages, table, titles)
    with open(out_dir / "table.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["episode", "method", "runs", *titles, *(f"{t} ci_low" for t in titles),
                    *(f"{t} ci_high" for t in titles)])
        for t in table:  # an episode's row has no interval: empty cells, so every row has the header's fields
            w.writerow([t["episode"], t["method"], t["runs"], *(t[k] for k in titles), *[""] * (2 * len(titles))])
        for a in [*averages, *seeds]:
            w.writerow([a["episode"], a["method"], a["runs"], *(a[k] for k in titles),
                        *(a[f"{k} CI"][0] for k in titles), *(a[f"{k} CI"][1] for k in titles)])
    md = [f"# Evaluation: suite `{cfg.suite_name}`, methods {', '.join(methods)}, {cfg.runs} run(s) per episode",
          "", f"Time, path length, speed and SW_step are averaged over successful runs ('-': none). "
          f"Wall time {elapsed:.1f} s. {interval_note}", *ORACLE_NOTE * ("oracle_static" in methods), "",
          "| Episode | Method | " + " | ".join(titles) + " |",
          "|---|---|" + "---|" * len(titles)]
    for t in table:
        md.append(f"| {t['episode']} | {t['method']} | " + " | ".join(_fmt(t[k]) for k in titles) + " |")
    for a in averages:
        md.append(f"| **average** | **{a['method']}** | " + " | ".join(_ci_cell(a, k) for k in titles) + " |")
    for a in seeds:
        md += ["", f"**{a['method']}**: mean over seeds of each seed's average, with a 95% interval over seeds "
               "and episodes (Student-t, variance = var(seed means) / seeds + var(episode means) / episodes).", "",
               "| Method | " + " | ".join(titles) + " |", "|---|" + "---|" * len(titles),
               f"| {a['method']} | " + " | ".join(_seed_cell(a, k) for k in titles) + " |"]
    paired = _paired_section(cfg, rows, md)
    (out_dir / "table.md").write_text("\n".join(md) + "\n")
    # keyed by metric name (the display titles are only for people: "columns" maps one to the other)
    keys = [c[0] for c in COLUMNS]
    summary = {"elapsed_s": elapsed, "methods": methods, "episodes": episodes,
               "columns": {k: t for k, t in zip(keys, titles, strict=True)},
               "average": {a["method"]: {k: a[t] for k, t in zip(keys, titles, strict=True)} for a in averages},
               "average_ci": {a["method"]: {k: list(a[f"{t} CI"]) for k, t in zip(keys, titles, strict=True)}
                              for a in averages},
               "seeds": {a["method"]: {k: [a[t], *a[f"{t} CI"]] for k, t in zip(keys, titles, strict=True)}
                         for a in seeds}}
    if paired is not None:
        summary["paired"] = paired
    summary.update(extra or {})
    (out_dir / "summary.json").write_text(json.dumps(json_safe(summary), indent=2))  # NaN (no successful run) -> null
    if cfg.plots and results is not None:
        from sfw_rl.results.plots import proxemics_chart, trajectory_plots

        proxemics_chart(rows, methods, out_dir / "proxemics.png")
        trajectory_plots(results, cfg.plot_episodes or episodes[:4], out_dir)
    print("\n".join(md))
    print(f"\nreport: {out_dir / 'table.md'} (csv: table.csv, runs.csv)")
    return summary


def _paired_section(cfg: EvaluateConfig, rows: list[dict], md: list[str]) -> dict | None:
    """With ``compare_to``: every method's paired difference to that method (:mod:`sfw_rl.results.paired`),
    appended to the Markdown ``md``; returned for summary.json (None without ``compare_to``)."""
    ref = cfg.compare_to
    if not ref:
        return None
    keys = [(k, scale) for k, _, scale in PAIRED_COLUMNS]
    per_episode = episode_differences(rows, ref, keys)
    diffs = paired_differences(per_episode, n_boot=cfg.n_boot, seed=cfg.seed)
    seeds = seed_differences(per_episode, [k for k, _ in keys])
    title = {k: t for k, t, _ in PAIRED_COLUMNS}
    shown = PAIRED_SHOWN

    def line(method: str, d: dict) -> str:
        return f"| {method} | " + " | ".join(f"{d[k][0]:+.2f} [{d[k][1]:+.2f}, {d[k][2]:+.2f}]"
                                             if not math.isnan(d[k][0]) else "-" for k in shown) + " |"

    md += ["", f"**Paired difference to {ref}**: each method minus {ref} on the same runs (the same "
           "randomisation draw), averaged per episode, then over episodes; 95% bootstrap interval over the "
           "episodes. Seed rows: the mean of the seeds' differences, 95% interval over seeds and episodes "
           "(Student-t, variance = var(seed means) / seeds + var(episode means) / episodes).", "",
           "| Method | " + " | ".join(title[k] for k in shown) + " |", "|---|" + "---|" * len(shown),
           *(line(m, d) for m, d in diffs.items()), *(line(m, d) for m, d in seeds.items())]
    return {"reference": ref, "interval": "bootstrap over episodes (seeds: Student-t over seeds and episodes)",
            "methods": {m: {k: list(v) for k, v in d.items()} for m, d in diffs.items()},
            "seeds": {m: {k: list(v) for k, v in d.items()} for m, d in seeds.items()}}
