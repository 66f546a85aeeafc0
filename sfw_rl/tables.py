"""Rebuild an evaluation's tables from its runs, or merge several evaluations into one report.

    python -m sfw_rl.tables <evaluation folder> [<evaluation folder> ...] --out DIR [--compare-to METHOD]

An evaluation spends minutes to hours running episodes and seconds computing its tables, and every number
in table.md, table.csv and summary.json comes from its runs.csv. So a finished evaluation can be
re-tabulated without running anything: with another ``--compare-to`` reference, or with this build's
statistics.

Several folders are merged run by run, which is how training seeds are added to an evaluation after the
fact (evaluate the new checkpoints beside one baseline, then merge with the first evaluation):

* the folders must have evaluated the same episodes with the same draws (the same scenario set, evaluation
  seed and number of runs), since paired differences pair runs by their draw;
* a method evaluated in several folders (a baseline) must have given the same runs in each, to the last
  digit: that checks the draws really were shared, and the baseline is kept once;
* each folder's ``sfw_sac@<i>`` are renumbered after those of the folders before it (folder 1's three
  checkpoints stay @0-@2, folder 2's @0 becomes @3, ...), and summary.json lists the checkpoints in the
  new order.

Nothing is overwritten: ``--out`` must not hold a report already. The new folder also gets
``evaluation.yaml`` (the settings its runs were made with, the merged checkpoint list), so it can itself be
re-tabulated or merged again, as a folder of ``evaluate`` can through its ``.hydra/config.yaml``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import yaml

from sfw_rl.config import EvaluateConfig
from sfw_rl.results.report import COLUMNS, write_tables

OUTCOMES = ("success", "collision", "timeout")
TEXT_FIELDS = ("world", "episode", "method")
# the evaluate settings that decide which runs a folder holds: merged folders must agree on them
SAME_DRAWS = ("scenario", "suite_name", "seed", "runs")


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


def merge(folders: list[Path]) -> tuple[list[dict], dict, list[str]]:
    """The runs of every folder as one evaluation: (rows, settings of the first folder, checkpoints in the
    merged ``sfw_sac@<i>`` order)."""
    first_settings = None
    rows: list[dict] = []
    seen: dict[tuple, dict] = {}  # (world, episode, run, method) -> row, for the methods kept once
    draws: set[tuple] | None = None
    checkpoints: list[str] = []
    for folder in folders:
        settings, runs = read_settings(folder), read_runs(folder)
        if first_settings is None:
            first_settings = settings
        else:
            for k in SAME_DRAWS:
                if settings[k] != first_settings[k]:
                    raise TablesError(f"{folder}: evaluated with another {k} than {folders[0]}, so its runs are "
                                      "not the same draws and cannot be paired")
        folder_draws = {(r["world"], r["episode"], r["run"]) for r in runs}
        if draws is not None and folder_draws != draws:
            raise TablesError(f"{folder}: holds other episodes or runs than {folders[0]} "
                              f"({len(folder_draws ^ draws)} differ)")
        draws = folder_draws
        offset = len(checkpoints)
        single = [settings["checkpoint"]] if settings.get("checkpoint") else []
        paths = [*single, *(settings.get("checkpoints") or [])]
        several = len(paths) > 1
        checkpoints += paths if several else []
        for r in runs:
            base, at, k = r["method"].partition("@")
            if several and base == "sfw_sac" and at and k.isdigit():
                rows.append({**r, "method": f"sfw_sac@{offset + int(k)}"})
                continue
            key = (r["world"], r["episode"], r["run"], r["method"])
            if key in seen:
                differs = _same(r, seen[key])
                if differs is not None:
                    raise TablesError(f"{folder}: {r['method']} gave another {differs} than in an earlier folder "
                                      f"({r['world']} {r['episode']} run {r['run']}): a method in several folders "
                                      "must have run the same draws (evaluate several checkpoints with "
                                      "checkpoints=[...], so each is its own sfw_sac@<i>)")
                continue
            seen[key] = r
            rows.append(r)
    assert first_settings is not None
    return rows, first_settings, checkpoints


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m sfw_rl.tables", description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path, help="evaluation folders (each with runs.csv and .hydra/)")
    parser.add_argument("--out", type=Path, required=True, help="folder for the new report (must not hold one)")
    parser.add_argument("--compare-to", default=None,
                        help="report every method's paired difference to this one (default: the first folder's)")
    args = parser.parse_args(argv)
    try:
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
