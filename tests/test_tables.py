"""``python -m sfw_rl.tables``: an evaluation's tables rebuilt from its runs.csv, and evaluations merged."""

from __future__ import annotations

import csv
import json
import math

import pytest
import yaml

from sfw_rl.config import EvaluateConfig
from sfw_rl.results.metrics import METRIC_KEYS
from sfw_rl.results.report import write_tables
from sfw_rl.tables import main

SETTINGS = {"scenario": {"name": "validation", "num_scenarios": 2}, "suite_name": "custom", "seed": 0,
            "runs": 2, "n_boot": 200, "compare_to": None}


def _run(episode: str, method: str, run: int, success: bool, intimate: float) -> dict:
    metrics = {k: 0.0 for k in METRIC_KEYS if k != "success"}
    return {"world": "w", "episode": episode, "method": method, "run": run, "success": success,
            "collision": False, "timeout": not success, **metrics,
            "path_length": 5.0 + run if success else math.nan, "proxemics_intimate": intimate}


# dwa and two checkpoints on 2 episodes x 2 runs; success per (episode, run) written out
DWA = [_run("a", "dwa", 0, True, 10.0), _run("a", "dwa", 1, False, 20.0),
       _run("b", "dwa", 0, False, 30.0), _run("b", "dwa", 1, False, 40.0)]


def _policy(method: str, wins: tuple[bool, bool, bool, bool]) -> list[dict]:
    return [_run(ep, method, r, ok, 5.0) for (ep, r), ok in zip((("a", 0), ("a", 1), ("b", 0), ("b", 1)), wins,
                                                                strict=True)]


def _folder(tmp_path, name: str, rows: list[dict], checkpoints: list[str], **settings):
    folder = tmp_path / name
    (folder / ".hydra").mkdir(parents=True)
    cfg = {**SETTINGS, **settings, "checkpoints": checkpoints, "checkpoint": None}
    (folder / ".hydra" / "config.yaml").write_text(yaml.safe_dump(cfg))
    write_tables(EvaluateConfig(seed=cfg["seed"], runs=cfg["runs"], n_boot=cfg["n_boot"], plots=False), rows,
                 folder, elapsed=3.0)
    return folder


def _averages(folder) -> dict:
    return {r["method"]: r for r in csv.DictReader(open(folder / "table.csv")) if r["episode"] == "average"}


def test_a_rebuilt_report_is_the_original_and_takes_another_reference(tmp_path, capsys):
    a = _folder(tmp_path, "a", [*DWA, *_policy("sfw_sac@0", (True, True, False, True)),
                                *_policy("sfw_sac@1", (True, False, True, True))], ["p0.pt", "p1.pt"])
    assert main([str(a), "--out", str(tmp_path / "same")]) == 0
    assert (tmp_path / "same" / "table.csv").read_text() == (a / "table.csv").read_text()
    assert (tmp_path / "same" / "runs.csv").read_text() == (a / "runs.csv").read_text()
    assert main([str(a), "--out", str(tmp_path / "paired"), "--compare-to", "dwa"]) == 0
    summary = json.loads((tmp_path / "paired" / "summary.json").read_text())
    # sfw_sac@0 - dwa: episode a (1-1, 1-0) -> +50, episode b (0-0, 1-0) -> +50
    assert summary["paired"]["methods"]["sfw_sac@0"]["success"][0] == pytest.approx(50.0)
    assert summary["checkpoints"] == ["p0.pt", "p1.pt"] and summary["sources"] == [str(a)]
    assert "sfw_sac@1: p1.pt" in capsys.readouterr().out


def test_evaluations_merge_with_their_seeds_renumbered(tmp_path):
    a = _folder(tmp_path, "a", [*DWA, *_policy("sfw_sac@0", (True, True, False, True)),
                                *_policy("sfw_sac@1", (True, False, True, True))], ["p0.pt", "p1.pt"])
    b = _folder(tmp_path, "b", [*DWA, *_policy("sfw_sac@0", (False, True, True, True)),
                                *_policy("sfw_sac@1", (True, True, True, True))], ["p2.pt", "p3.pt"])
    out = tmp_path / "merged"
    assert main([str(a), str(b), "--out", str(out), "--compare-to", "dwa"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["methods"] == ["dwa", "sfw_sac@0", "sfw_sac@1", "sfw_sac@2", "sfw_sac@3"]
    assert summary["checkpoints"] == ["p0.pt", "p1.pt", "p2.pt", "p3.pt"]
    # the merged folder is itself an evaluation folder: it can be re-tabulated (and merged again)
    assert main([str(out), "--out", str(tmp_path / "again"), "--compare-to", "dwa"]) == 0
    assert (tmp_path / "again" / "table.csv").read_text() == (out / "table.csv").read_text()
    assert json.loads((tmp_path / "again" / "summary.json").read_text())["checkpoints"] == summary["checkpoints"]
    # b's sfw_sac@1 won every run: it is the merged @3; dwa is kept once (4 runs, not 8)
    assert summary["average"]["sfw_sac@3"]["success"] == pytest.approx(100.0)
    assert _averages(out)["dwa"]["runs"] == "4"
    # the seed row over 4 seeds: successes 75, 75, 75, 100 %
    assert summary["seeds"]["sfw_sac (4 seeds)"]["success"][0] == pytest.approx(81.25)
    assert "sfw_sac (4 seeds)" in summary["paired"]["seeds"]


@pytest.mark.parametrize("change, message", [
    ({"seed": 1}, "evaluated with another seed than"),
    ({"runs": 3}, "evaluated with another runs than"),
])
def test_folders_of_other_draws_are_refused(tmp_path, capsys, change, message):
    a = _folder(tmp_path, "a", [*DWA, *_policy("sfw_sac@0", (True,) * 4), *_policy("sfw_sac@1", (True,) * 4)],
                ["p0.pt", "p1.pt"])
    b = _folder(tmp_path, "b", [*DWA, *_policy("sfw_sac@0", (True,) * 4), *_policy("sfw_sac@1", (True,) * 4)],
                ["p2.pt", "p3.pt"], **change)
    assert main([str(a), str(b), "--out", str(tmp_path / "m")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"tables: {b}: {message} {a}") and err.count("\n") == 1
    assert not (tmp_path / "m").exists()


def test_a_baseline_that_differs_between_folders_is_refused(tmp_path, capsys):
    a = _folder(tmp_path, "a", [*DWA, *_policy("sfw_sac@0", (True,) * 4), *_policy("sfw_sac@1", (True,) * 4)],
                ["p0.pt", "p1.pt"])
    other = [dict(r) for r in DWA]
    other[3]["proxemics_intimate"] = 41.0
    b = _folder(tmp_path, "b", [*other, *_policy("sfw_sac@0", (True,) * 4), *_policy("sfw_sac@1", (True,) * 4)],
                ["p2.pt", "p3.pt"])
    assert main([str(a), str(b), "--out", str(tmp_path / "m")]) == 2
    assert capsys.readouterr().err.startswith(
        f"tables: {b}: dwa gave another proxemics_intimate than in an earlier folder (w b run 1)")


def test_other_episodes_are_refused(tmp_path, capsys):
    a = _folder(tmp_path, "a", DWA, [])
    b = _folder(tmp_path, "b", DWA[:3], [])
    assert main([str(a), str(b), "--out", str(tmp_path / "m")]) == 2
    assert capsys.readouterr().err == f"tables: {b}: holds other episodes or runs than {a} (1 differ)\n"


def test_bad_folders_get_one_line_and_nothing_is_overwritten(tmp_path, capsys):
    a = _folder(tmp_path, "a", DWA, [])
    before = (a / "table.md").read_text()
    assert main([str(a), "--out", str(a)]) == 2
    assert capsys.readouterr().err == f"tables: {a}: holds a report already; name another --out (nothing was written)\n"
    assert (a / "table.md").read_text() == before
    assert main([str(a), "--out", str(tmp_path / "t.md")]) == 2  # a file name, not the report's folder
    assert capsys.readouterr().err.startswith(f"tables: {tmp_path / 't.md'}: --out is the folder for the new report")
    assert not (tmp_path / "t.md").exists()
    assert main([str(a), "--out", str(tmp_path / "x"), "--compare-to", "sfw"]) == 2
    assert capsys.readouterr().err == "tables: --compare-to: 'sfw' is not among the runs' methods (dwa)\n"

    broken = tmp_path / "broken"
    (broken / ".hydra").mkdir(parents=True)
    (broken / ".hydra" / "config.yaml").write_text(yaml.safe_dump(SETTINGS))
    rows = (a / "runs.csv").read_text().replace("True", "yes", 1)
    (broken / "runs.csv").write_text(rows)
    assert main([str(broken), "--out", str(tmp_path / "y")]) == 2
    assert capsys.readouterr().err == (f"tables: {broken / 'runs.csv'}: line 2: an outcome must be True or False, "
                                       "got 'yes'\n")
    (broken / "runs.csv").write_text("a,b\n1,2\n")
    assert main([str(broken), "--out", str(tmp_path / "y")]) == 2
    assert "not an evaluation's runs.csv (no column 'world')" in capsys.readouterr().err
    (broken / ".hydra" / "config.yaml").write_text("seed: [1\n")
    assert main([str(broken), "--out", str(tmp_path / "y")]) == 2
    assert capsys.readouterr().err.startswith(f"tables: {broken / '.hydra' / 'config.yaml'}: not valid YAML")
    assert main([str(tmp_path / "nowhere"), "--out", str(tmp_path / "y")]) == 2
    assert "cannot read the evaluation's config" in capsys.readouterr().err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_a_one_checkpoint_folder_is_one_more_seed(tmp_path):
    a = _folder(tmp_path, "a", [*DWA, *_policy("sfw_sac@0", (True, True, False, True)),
                                *_policy("sfw_sac@1", (True, False, True, True))], ["p0.pt", "p1.pt"])
    b = _folder(tmp_path, "b", [*DWA, *_policy("sfw_sac", (True,) * 4)], [])
    settings = yaml.safe_load((b / ".hydra" / "config.yaml").read_text())
    (b / ".hydra" / "config.yaml").write_text(yaml.safe_dump({**settings, "checkpoint": "p2.pt"}))
    assert main([str(a), str(b), "--out", str(tmp_path / "m")]) == 0
    summary = json.loads((tmp_path / "m" / "summary.json").read_text())
    assert summary["methods"] == ["dwa", "sfw_sac@0", "sfw_sac@1", "sfw_sac@2"]
    assert summary["checkpoints"] == ["p0.pt", "p1.pt", "p2.pt"] and "sfw_sac (3 seeds)" in summary["seeds"]
    # alone, a one-checkpoint folder keeps its plain name
    assert main([str(b), "--out", str(tmp_path / "b2")]) == 0
    assert json.loads((tmp_path / "b2" / "summary.json").read_text())["methods"] == ["dwa", "sfw_sac"]


def test_merges_that_would_mislead_are_refused(tmp_path, capsys):
    a = _folder(tmp_path, "a", [*DWA, *_policy("sfw_sac@0", (True,) * 4), *_policy("sfw_sac@1", (True,) * 4)],
                ["p0.pt", "p1.pt"])
    twice = _folder(tmp_path, "twice", [*DWA, *_policy("sfw_sac@0", (True,) * 4), *_policy("sfw_sac@1", (True,) * 4)],
                    ["p0.pt", "p3.pt"])
    assert main([str(a), str(twice), "--out", str(tmp_path / "m")]) == 2
    assert capsys.readouterr().err == (f"tables: {twice}: checkpoint p0.pt was evaluated in {a} too; a seed counted "
                                       "twice would narrow the seeds' interval\n")
    planner = _folder(tmp_path, "planner", DWA, [], planner={"compile": False})
    assert main([str(a), str(planner), "--out", str(tmp_path / "m")]) == 2
    assert capsys.readouterr().err.startswith(f"tables: {planner}: evaluated with another planner than {a}")
    alone = _folder(tmp_path, "alone", [*_policy("sfw_sac@0", (True,) * 4), *_policy("sfw_sac@1", (True,) * 4)],
                    ["p4.pt", "p5.pt"])
    assert main([str(a), str(alone), "--out", str(tmp_path / "m")]) == 2
    assert capsys.readouterr().err.startswith(f"tables: {alone}: shares no method with the folders before it")
    assert not (tmp_path / "m").exists()
