"""The evaluation app: single-scenario runs, the table, reproducibility, bad input."""

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _mean(xs):
    xs = [x for x in xs if not math.isnan(x)]
    return sum(xs) / len(xs) if xs else math.nan


def check_table_against_runs(out: Path) -> None:
    """Every cell of table.csv is the mean of its runs in runs.csv (success-only columns over successful
    runs), computed here from the CSV; the average row is the mean of the episode cells."""
    runs = list(csv.DictReader(open(out / "runs.csv")))
    table = list(csv.DictReader(open(out / "table.csv")))
    header, *rows = list(csv.reader(open(out / "table.csv")))
    assert all(len(r) == len(header) for r in rows)  # a rectangle: strict CSV readers take it too
    columns = {"Success %": "success", "Collision %": "collision", "Time-out %": "timeout",
               "Time [s]": "time_to_goal", "PL [m]": "path_length", "v_avg [m/s]": "avg_speed",
               "SW_step": "sw_step", "intimate %": "proxemics_intimate", "person coll.": "person_collisions",
               "min dist [m]": "min_dist_people"}
    success_only = {"Time [s]", "PL [m]", "v_avg [m/s]", "SW_step"}
    cells = {}
    for row in table:
        if row["episode"] == "average":
            continue
        sel = [r for r in runs if r["episode"] == row["episode"] and r["method"] == row["method"]]
        assert int(row["runs"]) == len(sel) > 0
        for title, key in columns.items():
            if title.endswith(" %") and key in ("success", "collision", "timeout"):
                want = 100.0 * _mean([float(r[key] == "True") for r in sel])
            else:
                want = _mean([float(r[key]) for r in sel if r["success"] == "True" or title not in success_only])
            got = float(row[title])
            assert (math.isnan(got) and math.isnan(want)) or got == pytest.approx(want, rel=1e-6, abs=1e-9), \
                (row["episode"], row["method"], title, got, want)
            cells.setdefault((row["method"], title), []).append(got)
    for row in table:
        if row["episode"] == "average":
            for title in columns:
                want = _mean(cells[(row["method"], title)])
                got = float(row[title])
                assert (math.isnan(got) and math.isnan(want)) or got == pytest.approx(want, rel=1e-6), title


def run_eval(tmp_path: Path, *overrides: str, timeout: int = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "sfw_rl.evaluate", *overrides], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=timeout)


@pytest.mark.integration
def test_single_scenario_with_sfw_and_dwa(tmp_path):
    """One scenario under each planner; the DWA run also records (record.mcap=true): one file per episode
    under recordings/, printed at the end, holding the evaluation's config directly under meta.config and
    its seed beside world, scenario and method."""
    from sfw_rl.record import read_episode

    for planner in ("sfw", "dwa"):
        out = tmp_path / planner
        record = ["record.mcap=true", "seed=3"] if planner == "dwa" else []
        r = run_eval(tmp_path, f"planner={planner}", "scenario=crossing", "plots=false", *record,
                     f"hydra.run.dir={out}")
        assert r.returncode == 0, r.stderr[-3000:]
        if record:
            files = sorted((out / "recordings").glob("*.mcap"))
            assert [f.name for f in files] == ["default_crossing_planner_0.mcap"]
            assert f"recordings: {out / 'recordings'} (1 files;" in r.stdout
            meta = read_episode(files[0]).record.meta
            assert (meta["world"], meta["scenario"], meta["method"], meta["seed"]) == ("default", "crossing",
                                                                                      "planner", 3)
            assert meta["config"]["seed"] == 3 and meta["config"]["planner"]["weights"][4] == 0.0
            assert "config" not in meta["config"]
        assert "Success %" in r.stdout
        rows = list(csv.DictReader(open(out / "runs.csv")))
        assert len(rows) == 1 and rows[0]["episode"] == "crossing"
        assert float(rows[0]["path_length"]) > 0
        # exactly one outcome per run
        assert sum(rows[0][k] == "True" for k in ("success", "collision", "timeout")) <= 1
        check_table_against_runs(out)


@pytest.mark.integration
def test_same_seed_same_table_and_plots(tmp_path):
    tables = []
    for i in range(2):
        out = tmp_path / f"run{i}"
        r = run_eval(tmp_path, "methods=[dwa,sfw]", "runs=2", "scenario=passing", "n_boot=200", "compare_to=dwa",
                     f"hydra.run.dir={out}")
        assert r.returncode == 0, r.stderr[-3000:]
        text = (out / "table.csv").read_text()
        tables.append(text)
        check_table_against_runs(out)
        # compare_to: sfw - dwa run by run, from runs.csv (one episode: the mean over its two runs)
        runs = {(r["method"], r["run"]): r for r in csv.DictReader(open(out / "runs.csv"))}
        want = _mean([100.0 * ((runs[("sfw", k)]["success"] == "True") - (runs[("dwa", k)]["success"] == "True"))
                      for k in ("0", "1")])
        paired = json.loads((out / "summary.json").read_text())["paired"]
        assert paired["reference"] == "dwa" and paired["methods"]["sfw"]["success"][0] == pytest.approx(want)
        assert "**Paired difference to dwa**" in r.stdout
        runs = list(csv.DictReader(open(out / "runs.csv")))
        assert sorted((r["method"], r["run"]) for r in runs) == [("dwa", "0"), ("dwa", "1"), ("sfw", "0"), ("sfw", "1")]
        assert (out / "proxemics.png").stat().st_size > 1000
        assert list(out.glob("traj_*.png"))
    assert tables[0] == tables[1]


@pytest.mark.integration
def test_unknown_method_is_refused(tmp_path):
    r = run_eval(tmp_path, "methods=[dwa,magic]", f"hydra.run.dir={tmp_path / 'x'}")
    assert r.returncode == 2 and "unknown method 'magic'" in r.stderr


@pytest.mark.integration
def test_sfw_sac_needs_a_checkpoint(tmp_path):
    r = run_eval(tmp_path, "methods=[sfw_sac]", f"hydra.run.dir={tmp_path / 'x'}")
    assert r.returncode == 2 and "checkpoint" in r.stderr



@pytest.mark.integration
def test_a_scenario_with_problems_runs_with_a_warning_naming_them(tmp_path):
    """A world file whose person walks through a wall: the evaluation still runs, and says first, on stderr,
    what `python -m sfw_rl.worlds check` would say about it."""
    import yaml

    world = {"name": "leaky", "bounds": [0, 0, 10, 4],
             "walls": [{"points": [[0, 0], [10, 0], [10, 4], [0, 4]], "closed": True}, {"points": [[5, 0], [5, 1.5]]}],
             "scenarios": {"through": {"robot": {"start": [1.0, 3.0, 0.0], "goal": [9.0, 3.0]}, "time_limit": 3,
                                       "pedestrians": [{"start": [3.0, 0.8], "waypoints": [[7.0, 0.8]],
                                                        "cyclic": False}]}}}
    path = tmp_path / "leaky.yaml"
    path.write_text(yaml.safe_dump(world))
    r = run_eval(tmp_path, "scenario=default", f"scenario.world={path}", "methods=[dwa]", "plots=false",
                 f"hydra.run.dir={tmp_path / 'out'}")
    assert r.returncode == 0, r.stderr[-3000:]
    assert (f"evaluate: warning: {path}: scenarios.through: pedestrian 0: route crosses a wall "
            "(python -m sfw_rl.worlds check)") in r.stderr
    assert len(list(csv.DictReader(open(tmp_path / "out" / "runs.csv")))) == 1
    assert "report: " in (tmp_path / "out" / "evaluate.log").read_text()  # the folder keeps what it printed


@pytest.mark.integration
def test_a_layout_whose_doors_split_the_generators_roadmap_is_said(tmp_path):
    """Two rooms joined by a 1.0 m door that the roadmap's clearance does not pass: scenario=layout draws in
    one room only, and the evaluation says so before it runs (as `worlds check` does)."""
    import yaml

    rooms = {"name": "two_rooms", "bounds": [0, 0, 12, 6],
             "walls": [{"points": [[0, 0], [12, 0], [12, 6], [0, 6]], "closed": True},
                       {"points": [[6, 0], [6, 2.5]]}, {"points": [[6, 3.5], [6, 6]]}],
             "scenarios": {"door": {"robot": {"start": [2.0, 3.0, 0.0], "goal": [10.0, 3.0]}}}}
    path = tmp_path / "two_rooms.yaml"
    path.write_text(yaml.safe_dump(rooms))
    r = run_eval(tmp_path, "scenario=layout", f"scenario.world={path}", "scenario.num_scenarios=1",
                 "scenario.generator.min_path_length=2", "methods=[dwa]", "plots=false",
                 f"hydra.run.dir={tmp_path / 'out'}")
    assert r.returncode == 0, r.stderr[-3000:]
    assert (f"evaluate: warning: {path}: scenario generator: draws in 50% of the free space the world's scenarios "
            "use: its roadmap does not join the rest") in r.stderr


def test_an_evaluated_set_that_shares_scenarios_with_the_checkpoints_own_sets_is_said():
    """Generated scenario i depends only on (world, generator settings, seed, i): evaluating on the shipped
    policy's validation set, or on scenario=layout in a world whose run validated there (seed 1 both, 64
    and 128 scenarios), shares scenarios with what best.pt was chosen on; the reporting sets do not."""
    from dataclasses import asdict, replace

    from sfw_rl.evaluate import shared_draws
    from sfw_rl.runs.policy_io import load_policy_and_config
    from sfw_rl.worlds.config import GeneratorConfig, ScenarioConfig

    _, trained = load_policy_and_config(str(ROOT / "models" / "sfw_sac_default" / "best.pt"))
    validation = ScenarioConfig(num_scenarios=64, seed=1, include_world_scenarios=False)
    (line,) = shared_draws(validation, trained)
    assert line == ("the first 64 of these 64 generated scenarios are the checkpoint's validation set, on which "
                    "its best.pt was chosen (the same world, generator settings and seed 1): a score on them is "
                    "optimistic; another scenario.seed draws a disjoint set")
    assert shared_draws(replace(validation, seed=2, num_scenarios=256), trained) == []  # scenario=fresh
    assert "training set" in shared_draws(replace(validation, seed=0, num_scenarios=10), trained)[0]
    layout = ScenarioConfig(world="rooms", num_scenarios=128, seed=1, include_world_scenarios=False,
                            generator=GeneratorConfig(holdout=[]))
    assert shared_draws(layout, trained) == []  # the shipped policy validated in the paper's world
    own = {"scenario": asdict(replace(layout, num_scenarios=1000, seed=0)),
           "evaluation": {"episodes": [], "scenario": asdict(replace(layout, num_scenarios=64))}}
    (line,) = shared_draws(layout, own)
    assert line.startswith("the first 64 of these 128 generated scenarios are the checkpoint's validation set")
    assert shared_draws(replace(layout, seed=2), own) == []
    assert shared_draws(layout, own, robot_radius=0.3) == []  # another robot radius draws other scenarios
    (line,) = shared_draws(replace(layout, num_scenarios=10, seed=0), {"scenario": own["scenario"]})
    assert "training set" in line  # a config with no evaluation group: no validation set is assumed
