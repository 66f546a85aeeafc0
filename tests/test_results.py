"""The committed reports under results/ are what this build's statistics make of their runs, and the
README's headline numbers are theirs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from sfw_rl.tables import main

ROOT = Path(__file__).resolve().parents[1]
FIVE_SEEDS = ROOT / "results" / "2026-12-21_sac_default_5_seeds"


@pytest.mark.parametrize("name", ["fresh", "validation", "office", "paper"])
def test_a_committed_report_is_rebuilt_from_its_runs(tmp_path, name, capsys):
    folder = FIVE_SEEDS / name
    assert main([str(folder), "--out", str(tmp_path / name)]) == 0
    capsys.readouterr()
    rebuilt = (tmp_path / name / "table.md").read_text()
    assert rebuilt == (folder / "table.md").read_text()
    settings = yaml.safe_load((folder / "evaluation.yaml").read_text())
    assert settings["compare_to"] == "static_best" and len(settings["checkpoints"]) == 5
    assert all((ROOT / p).is_file() for p in settings["checkpoints"])  # the committed copies


def test_the_readme_quotes_the_five_seed_reports():
    readme = (ROOT / "README.md").read_text()
    for name, success, paired in [("fresh", "77.3", "+6.6 [+1.3, +11.9]"), ("validation", "79.2", "+5.0 [-1.4, +11.4]"),
                                  ("office", "73.8", "+9.7 [+2.7, +16.7]"), ("paper", "92.7", "+3.5 [-2.9, +9.9]")]:
        summary = json.loads((FIVE_SEEDS / name / "summary.json").read_text())
        mean = summary["seeds"]["sfw_sac (5 seeds)"]["success"][0]
        m, lo, hi = summary["paired"]["seeds"]["sfw_sac (5 seeds)"]["success"]
        assert f"{mean:.1f}" == success and f"{m:+.1f} [{lo:+.1f}, {hi:+.1f}]" == paired, name
        assert paired in readme
