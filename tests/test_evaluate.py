"""The evaluation app: single-scenario runs, the table, reproducibility, bad input."""

import csv
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_eval(tmp_path: Path, *overrides: str, timeout: int = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run([sys.executable, "-m", "sfw_rl.evaluate", *overrides], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_single_scenario_with_sfw_and_dwa(tmp_path):
    for planner in ("sfw", "dwa"):
        out = tmp_path / planner
        r = run_eval(tmp_path, f"planner={planner}", "scenario=crossing", "plots=false", f"hydra.run.dir={out}")
        assert r.returncode == 0, r.stderr[-3000:]
        assert "Success %" in r.stdout
        rows = list(csv.DictReader(open(out / "runs.csv")))
        assert len(rows) == 1 and rows[0]["episode"] == "crossing"
        assert float(rows[0]["path_length"]) > 0


def test_same_seed_same_table_and_plots(tmp_path):
    tables = []
    for i in range(2):
        out = tmp_path / f"run{i}"
        r = run_eval(tmp_path, "methods=[dwa,sfw]", "runs=2", "scenario=passing", "n_boot=200",
                     f"hydra.run.dir={out}")
        assert r.returncode == 0, r.stderr[-3000:]
        text = (out / "table.csv").read_text()
        tables.append(text)
        assert (out / "proxemics.png").stat().st_size > 1000
        assert list(out.glob("traj_*.png"))
    assert tables[0] == tables[1]


def test_unknown_method_is_refused(tmp_path):
    r = run_eval(tmp_path, "methods=[dwa,magic]", f"hydra.run.dir={tmp_path / 'x'}")
    assert r.returncode == 2 and "unknown method 'magic'" in r.stderr


def test_sfw_sac_needs_a_checkpoint(tmp_path):
    r = run_eval(tmp_path, "methods=[sfw_sac]", f"hydra.run.dir={tmp_path / 'x'}")
    assert r.returncode == 2 and "checkpoint" in r.stderr
