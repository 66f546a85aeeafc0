"""Rebuild an evaluation's tables from its runs, or merge several evaluations into one report.

    python -m sfw_rl.tables <evaluation folder> [<evaluation folder> ...] --out DIR [--compare-to METHOD]

An evaluation spends minutes to hours running episodes and seconds computing its tables, and every number
in table.md, table.csv and summary.json comes from its runs.csv. So a finished evaluation can be
re-tabulated without running anything: with another ``--compare-to`` reference, or with this build's
statistics.

Several folders are merged run by run, which is how training seeds are added to an evaluation after the
fact (evaluate the new checkpoints beside one baseline, then merge with the first evaluation):

* the folders must have evaluated the same episodes with the same draws: every setting the same (the
  scenario set, evaluation seed, number of runs, simulator, planner, ...) but the methods, checkpoints and
  reporting ones, since paired differences pair runs by their draw;
* every folder shares a method with the folders before it (a baseline), and that method must have given
  the same runs in each, to the last digit: that checks the draws really were shared; it is kept once;
* each folder's policies are renumbered after those of the folders before it (folder 1's three
  checkpoints stay @0-@2, folder 2's @0, or its plain ``sfw_sac`` if it had one checkpoint, becomes @3,
  ...), a checkpoint evaluated in two folders is refused (it would count as two seeds), and summary.json
  lists the checkpoints in the new order.

Nothing is overwritten: ``--out`` must not hold a report already. The new folder also gets
``evaluation.yaml`` (the settings its runs were made with, the merged checkpoint list), so it can itself be
re-tabulated or merged again, as a folder of ``evaluate`` can through its ``.hydra/config.yaml``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
from pathlib import Path

import yaml

from sfw_rl.config import EvaluateConfig
from sfw_rl.results.report import COLUMNS, write_tables

OUTCOMES = ("success", "collision", "timeout")
TEXT_FIELDS = ("world", "episode", "method")
# the evaluate settings every folder must have (they decide which runs it holds)
SAME_DRAWS = ("scenario", "suite_name", "seed", "runs")
# the settings that do not change a method's runs (what else ran, how it is reported, threads): merged
# folders must agree on every other one
NOT_DRAWS = ("checkpoint", "checkpoints", "methods", "compare_to", "n_boot", "plots", "plot_episodes", "threads",
             "name", "record", "sources")


class TablesError(ValueError):
    """A folder that cannot be read or merged; the message names the folder and what is wrong."""


def read_runs(folder: Path) -> list[dict]:
    """The runs of an evaluation folder's runs.csv, typed as :func:`sfw_rl.results.report.run_rows` made them."""
    path = folder / "runs.csv"
    try:
        with open(path, newline="") as f:
            reader = csv.DictReader(f)
            fields = reader.fieldnames or []
            missing = [k for k in (*TEXT_FIELDS, "run", *OUTCOMES, *(c[0] for c in COLUMNS)) if k not in fields]
            if missing:
                raise TablesError(f"{path}: not an evaluation's runs.csv (no column {missing[0]!r})")
            rows = []
            for line, r in enumerate(reader, start=2):
                try:
                    rows.append({**{k: r[k] for k in TEXT_FIELDS}, "run": int(r["run"]),
                                 **{k: _outcome(r[k]) for k in OUTCOMES},
                                 **{k: float(v) for k, v in r.items() if k not in (*TEXT_FIELDS, "run", *OUTCOMES)}})
                except (TypeError, ValueError) as e:
                    raise TablesError(f"{path}: line {line}: {e}") from None
    except OSError as e:
        raise TablesError(f"{path}: cannot read it ({e.strerror or e})") from None
    if not rows:
        raise TablesError(f"{path}: no runs in it")
    return rows


def _outcome(text: str) -> bool:
    if text not in ("True", "False"):
        raise ValueError(f"an outcome must be True or False, got {text!r}")
    return text == "True"


SETTINGS_FILE = "evaluation.yaml"


def read_settings(folder: Path) -> dict:
    """The evaluate config the folder was made with: Hydra's ``.hydra/config.yaml`` for a folder of
    ``evaluate``, ``evaluation.yaml`` for one this app wrote."""
    path = folder / SETTINGS_FILE
    if not path.exists():
        path = folder / ".hydra" / "config.yaml"
    try:
        cfg = yaml.safe_load(path.read_text())
    except OSError as e:
        raise TablesError(f"{path}: cannot read the evaluation's config ({e.strerror or e})") from None
    except yaml.YAMLError as e:
        raise TablesError(f"{path}: not valid YAML ({str(e).splitlines()[0]})") from None
    if not isinstance(cfg, dict) or any(k not in cfg for k in SAME_DRAWS):
        raise TablesError(f"{path}: not an evaluation's config (it needs {', '.join(SAME_DRAWS)})")
    return cfg


def _same(a: dict, b: dict) -> str | None:
    """The first metric on which two runs differ (NaN equals NaN), or None."""
    for k, v in a.items():
        w = b.get(k)
        if isinstance(v, float) and isinstance(w, float) and math.isnan(v) and math.isnan(w):
            continue
        if v != w:
            return k
    return None


def _checkpoints(settings: dict) -> list[str]:
    single = [settings["checkpoint"]] if settings.get("checkpoint") else []
    return [*single, *(settings.get("checkpoints") or [])]


def merge(folders: list[Path]) -> tuple[list[dict], dict, list[str]]:
    """The runs of every folder as one evaluation: (rows, settings of the first folder, checkpoints in the
    merged ``sfw_sac@<i>`` order; empty when there is one policy in all, which keeps its plain name)."""
    loaded = [(folder, read_settings(folder), read_runs(folder)) for folder in folders]
    first, first_settings, first_runs = loaded[0]
    numbered = sum(len(_checkpoints(settings)) for _, settings, _ in loaded) > 1
    columns = list(first_runs[0])
    draws = {(r["world"], r["episode"], r["run"]) for r in first_runs}
    rows: list[dict] = []
    seen: dict[tuple, dict] = {}  # (world, episode, run, method) -> row, for the methods kept once
    checkpoints: list[str] = []
    origin: dict[str, Path] = {}  # checkpoint -> the folder that evaluated it
    methods_before: set[str] = set()
    for folder, settings, runs in loaded:
        if folder is not first:
            differs = [k for k in sorted(set(settings) | set(first_settings))
                       if k not in NOT_DRAWS and settings.get(k) != first_settings.get(k)]
            if differs:
                raise TablesError(f"{folder}: evaluated with another {differs[0]} than {first}, so its runs are not "
                                  "the same draws and cannot be merged")
            if list(runs[0]) != columns:
                raise TablesError(f"{folder}: its runs.csv has other columns than {first}'s")
            folder_draws = {(r["world"], r["episode"], r["run"]) for r in runs}
            if folder_draws != draws:
                raise TablesError(f"{folder}: holds other episodes or runs than {first} "
                                  f"({len(folder_draws ^ draws)} differ)")
        for path in _checkpoints(settings):
            if os.path.normpath(path) in origin:
                raise TablesError(f"{folder}: checkpoint {path} was evaluated in {origin[os.path.normpath(path)]} "
                                  "too; a seed counted twice would narrow the seeds' interval")
            origin[os.path.normpath(path)] = folder
        offset = len(checkpoints)
        checkpoints += _checkpoints(settings)
        folder_methods: set[str] = set()
        for r in runs:
            method = "sfw_sac@0" if numbered and r["method"] == "sfw_sac" else r["method"]  # a one-policy folder
            base, at, k = method.partition("@")
            if numbered and base == "sfw_sac" and at and k.isdigit():
                rows.append({**r, "method": f"sfw_sac@{offset + int(k)}"})
                continue
            folder_methods.add(method)
            key = (r["world"], r["episode"], r["run"], method)
            if key in seen:
                differs = _same(r, seen[key])
                if differs is not None:
                    raise TablesError(f"{folder}: {method} gave another {differs} than in an earlier folder "
                                      f"({r['world']} {r['episode']} run {r['run']}), so the folders did not run "
                                      "the same draws")
                continue
            seen[key] = r
            rows.append(r)
        if folder is not first and not folder_methods & methods_before:
            raise TablesError(f"{folder}: shares no method with the folders before it, so nothing checks that it "
                              "ran their draws; evaluate one baseline (e.g. static_best) in every folder")
        methods_before |= folder_methods
    return rows, first_settings, checkpoints if numbered else []


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sfw_rl.tables", description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="evaluation folders (each with runs.csv and .hydra/)")
    parser.add_argument("--out", type=Path, required=True, help="folder for the new report (must not hold one)")
    parser.add_argument("--compare-to", default=None,
                        help="report every method's paired difference to this one (default: the first folder's)")
    args = parser.parse_args(argv)
    try:
        if args.out.suffix in (".md", ".csv", ".json") or args.out.is_file():
            raise TablesError(f"{args.out}: --out is the folder for the new report (table.md, table.csv, runs.csv, "
                              "summary.json), not a file name")
        if (args.out / "table.md").exists() or (args.out / "runs.csv").exists():
            raise TablesError(f"{args.out}: holds a report already; name another --out (nothing was written)")
        rows, settings, checkpoints = merge(args.folders)
        methods = list(dict.fromkeys(r["method"] for r in rows))
        compare_to = args.compare_to if args.compare_to is not None else settings.get("compare_to")
        if compare_to is not None and compare_to not in methods:
            raise TablesError(f"--compare-to: {compare_to!r} is not among the runs' methods ({', '.join(methods)})")
        cfg = EvaluateConfig(seed=settings["seed"], runs=settings["runs"], n_boot=settings.get("n_boot", 1000),
                             suite_name=settings["suite_name"], compare_to=compare_to, plots=False)
        elapsed = 0.0
        for folder in args.folders:
            try:
                elapsed += float(json.loads((folder / "summary.json").read_text()).get("elapsed_s") or 0.0)
            except (OSError, ValueError, AttributeError):
                pass  # the wall time is only reported; a folder without its summary still has its runs
        extra = {"sources": [str(f) for f in args.folders]}
        if checkpoints:
            extra["checkpoints"] = checkpoints
        write_tables(cfg, rows, args.out, elapsed, extra=extra)
        kept = {**settings, "compare_to": compare_to, "checkpoint": None if checkpoints else settings.get("checkpoint"),
                "checkpoints": checkpoints or settings.get("checkpoints") or [], "sources": extra["sources"]}
        (args.out / SETTINGS_FILE).write_text(yaml.safe_dump(kept, sort_keys=False))
    except TablesError as e:
        print(f"tables: {e}", file=sys.stderr)
        return 2
    for i, path in enumerate(checkpoints):
        print(f"sfw_sac@{i}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
