"""The committed reports under results/ are what this build's statistics make of their runs, and the
README's headline numbers are theirs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from sfw_rl.tables import main
from sfw_rl.worlds import scenario_config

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


SELECTION = ROOT / "results" / "2026-12-22_selection"


def test_the_shipped_policy_is_the_seed_the_selection_set_chose(tmp_path, capsys):
    # the selection report rebuilds from its runs, and the shipped best.pt is, byte for byte, the seed the
    # stated rule picks from it: the highest success %, a tie to the lower intimate %, then the lower seed
    assert main([str(SELECTION), "--out", str(tmp_path / "selection")]) == 0
    capsys.readouterr()
    assert (tmp_path / "selection" / "table.md").read_text() == (SELECTION / "table.md").read_text()
    summary = json.loads((SELECTION / "summary.json").read_text())
    seeds = {f"sfw_sac@{i}": int(Path(p).stem.removeprefix("seed")) for i, p in enumerate(summary["checkpoints"])}
    assert sorted(seeds.values()) == [0, 1, 2, 3, 4]
    avg = summary["average"]
    chosen = min(seeds, key=lambda m: (-avg[m]["success"], avg[m]["proxemics_intimate"], seeds[m]))
    shipped = (ROOT / "models" / "sfw_sac_default" / "best.pt").read_bytes()
    assert shipped == (ROOT / summary["checkpoints"][int(chosen.partition("@")[2])]).read_bytes()
    assert seeds[chosen] == 3 and f"{avg[chosen]['success']:.1f}" == "85.9"
    readme = (ROOT / "README.md").read_text()
    m, lo, hi = summary["paired"]["seeds"]["sfw_sac (5 seeds)"]["success"]
    base = " | ".join(f"{avg[k]['success']:.1f}" for k in ("dwa", "static_best", "stall_rule"))
    mean, mlo, mhi = summary["seeds"]["sfw_sac (5 seeds)"]["success"]
    assert (f"| selection (256 x 1; 2026-12-22) | {base} | {mean:.1f} [{mlo:.1f}, {mhi:.1f}] | "
            f"{m:+.1f} [{lo:+.1f}, {hi:+.1f}] |") in readme


def test_the_readme_pools_fresh_and_selection_as_their_runs_give():
    # the post-hoc pooled paired difference over both training-world sets (512 scenarios, 5 seeds), made by
    # the report's own paired machinery over the two sets' runs together (their scenario names differ)
    import csv

    from sfw_rl.results.paired import episode_differences, seed_differences

    readme = (ROOT / "README.md").read_text()
    rows = [{**r, "success": float(r["success"] == "True")}
            for path in (FIVE_SEEDS / "fresh" / "runs.csv", SELECTION / "runs.csv") for r in csv.DictReader(open(path))]
    for ref, quoted in [("static_best", "+5.2 [+1.2, +9.2] over static_best"),
                        ("stall_rule", "+0.5 [-3.5, +4.5] over stall_rule")]:
        diffs = episode_differences(rows, ref, [("success", 100.0)])
        assert {len(diffs[f"sfw_sac@{k}"]["success"]) for k in range(5)} == {512}
        m, lo, hi = seed_differences(diffs, ["success"])["sfw_sac (5 seeds)"]["success"]
        assert f"{m:+.1f} [{lo:+.1f}, {hi:+.1f}] over {ref}" == quoted and quoted in readme


def _ci(values: list[float], sign: str = "") -> str:
    """A report's ``[mean, low, high]`` as the README writes it."""
    m, lo, hi = values
    return f"{m:{sign}.1f} [{lo:{sign}.1f}, {hi:{sign}.1f}]"


LAYOUTS = ROOT / "results" / "2026-12-22_layouts"


@pytest.mark.parametrize("name", [f"{w}{g}" for g in ("", "_give_way") for w in ("rooms", "hall", "lcorridor")])
def test_the_layout_reports_rebuild_and_the_readme_quotes_them(tmp_path, name, capsys):
    # each layout's report rebuilds from its runs; the README's row is its numbers, with the difference to
    # stall_rule made by re-tabulating the same runs against it (lcorridor_give_way: planner.give_way=true)
    folder = LAYOUTS / name
    assert main([str(folder), "--out", str(tmp_path / "static")]) == 0
    assert main([str(folder), "--out", str(tmp_path / "stall"), "--compare-to", "stall_rule"]) == 0
    capsys.readouterr()
    assert (tmp_path / "static" / "table.md").read_text() == (folder / "table.md").read_text()
    settings = yaml.safe_load((folder / "evaluation.yaml").read_text())
    world, _, give_way = name.partition("_")
    layout = yaml.safe_load((ROOT / "conf" / "scenario" / "layout.yaml").read_text())
    layout.pop("defaults")
    # the set is exactly scenario=layout scenario.world=<name> (the preset the README tells users about)
    assert scenario_config(settings["scenario"]) == scenario_config({**layout, "world": world})
    assert settings["planner"]["give_way"] is bool(give_way)
    assert len(settings["checkpoints"]) == 5 and all((ROOT / p).is_file() for p in settings["checkpoints"])
    summary = json.loads((folder / "summary.json").read_text())
    stall = json.loads((tmp_path / "stall" / "summary.json").read_text())

    base = " | ".join(f"{summary['average'][k]['success']:.1f}" for k in ("dwa", "static_best", "stall_rule"))
    label = name.replace("_give_way", ", planner.give_way=true")
    row = (f"| {label} | {base} | {_ci(summary['seeds']['sfw_sac (5 seeds)']['success'])} | "
           f"{_ci(summary['paired']['seeds']['sfw_sac (5 seeds)']['success'], '+')} | "
           f"{_ci(stall['paired']['seeds']['sfw_sac (5 seeds)']['success'], '+')} |")
    assert row in (ROOT / "README.md").read_text()


GLANCE = [("fresh (training world, 256)", FIVE_SEEDS / "fresh"), ("selection (training world, 256)", SELECTION),
          ("validation (training world, 64 x 2; picks `best.pt`)", FIVE_SEEDS / "validation"),
          ("office (new layout, 128)", FIVE_SEEDS / "office"), ("rooms (new layout, 128)", LAYOUTS / "rooms"),
          ("hall (new layout, 128)", LAYOUTS / "hall"), ("lcorridor (new layout, 128)", LAYOUTS / "lcorridor"),
          ("paper suite (12 test episodes x 10)", FIVE_SEEDS / "paper")]


def test_the_readme_at_a_glance_table_is_the_committed_runs(tmp_path, capsys):
    # every row of README "Results at a glance", from the committed reports (re-tabulated against stall_rule
    # for its column); and its claims: SFW-SAC ahead of static_best and tied with stall_rule on every set
    readme = (ROOT / "README.md").read_text()

    for i, (label, folder) in enumerate(GLANCE):
        assert main([str(folder), "--out", str(tmp_path / str(i)), "--compare-to", "stall_rule"]) == 0
        capsys.readouterr()
        summary = json.loads((folder / "summary.json").read_text())
        stall = json.loads((tmp_path / str(i) / "summary.json").read_text())["paired"]["seeds"]["sfw_sac (5 seeds)"]
        paired = summary["paired"]["seeds"]["sfw_sac (5 seeds)"]
        base = " | ".join(f"{summary['average'][k]['success']:.1f}" for k in ("dwa", "static_best", "stall_rule"))
        row = (f"| {label} | {base} | {_ci(summary['seeds']['sfw_sac (5 seeds)']['success'])} | "
               f"{_ci(paired['success'], '+')} | {_ci(stall['success'], '+')} | "
               f"{_ci(paired['proxemics_intimate'], '+')} |")
        assert row in readme, label
        assert paired["success"][0] > 0 and stall["success"][1] < 0 < stall["success"][2], label
        assert all(summary["average"][m]["collision"] == 0 for m in summary["average"]), label
