"""The evaluation report, the sweep summary and the policy loader, on small hand-made inputs.

Expected table cells are means of the runs written out below by hand, not recomputed with report code.
"""

from __future__ import annotations

import csv
import json
import math
from types import SimpleNamespace

import pytest
import torch
import yaml
from torchrl.data import Bounded

from sfw_rl.agent.config import AgentConfig
from sfw_rl.agent.sac import make_actor
from sfw_rl.results.metrics import METRIC_KEYS
from sfw_rl.results.report import write_report
from sfw_rl.runs.checkpoint import CheckpointError, save_checkpoint
from sfw_rl.runs.policy_io import load_policy
from sfw_rl.sweep_summary import main as sweep_main
from sfw_rl.sweep_summary import rank

# ------------------------------------------------------------------ report

# runs: (episode, method, success, path_length, time_to_goal, proxemics_intimate, min_dist_people)
RUNS = [
    ("crossing", "sfw", True, 8.0, 20.0, 10.0, 0.9),
    ("crossing", "sfw", True, 9.0, 22.0, 0.0, 1.1),
    ("crossing", "sfw", False, 3.0, math.nan, 50.0, 0.1),
    ("crossing", "dwa", False, 2.0, math.nan, 40.0, 0.0),
    ("crossing", "dwa", False, 4.0, math.nan, 60.0, 0.2),
    ("crossing", "dwa", False, 6.0, math.nan, 20.0, 0.3),
    ("passing", "sfw", True, 5.0, 12.0, 0.0, 1.5),
    ("passing", "sfw", False, 1.0, math.nan, 30.0, 0.4),
    ("passing", "sfw", False, 6.0, math.nan, 0.0, 1.3),
    ("passing", "dwa", True, 4.0, 9.0, 25.0, 0.5),
    ("passing", "dwa", True, 4.5, 10.0, 5.0, 0.7),
    ("passing", "dwa", False, 1.5, math.nan, 90.0, 0.05),
]


def _results():
    n = len(RUNS)
    metrics = {k: torch.zeros(n, dtype=torch.float64) for k in METRIC_KEYS}
    for i, (_, _, ok, pl, ttg, intimate, dmin) in enumerate(RUNS):
        metrics["success"][i] = float(ok)
        metrics["path_length"][i] = pl
        metrics["time_to_goal"][i] = ttg
        metrics["proxemics_intimate"][i] = intimate
        metrics["min_dist_people"][i] = dmin
    success = torch.tensor([r[2] for r in RUNS])
    batch = SimpleNamespace(success=success, collision=~success, timeout=torch.zeros(n, dtype=torch.bool))
    return [SimpleNamespace(world="w", names=[r[0] for r in RUNS], methods=[r[1] for r in RUNS],
                            runs=[i % 3 for i in range(n)], batch=batch, metrics=metrics)]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    cfg = SimpleNamespace(suite_name="hand", runs=3, n_boot=200, seed=0, plots=False, plot_episodes=None,
                          compare_to=None)
    summary = write_report(cfg, _results(), out, elapsed=1.0)
    table = {(r["episode"], r["method"]): r for r in csv.DictReader(open(out / "table.csv"))}
    return out, summary, table


def test_table_cells_are_means_of_their_runs(report):
    _, _, table = report
    sfw_crossing = table[("crossing", "sfw")]
    assert float(sfw_crossing["runs"]) == 3
    assert float(sfw_crossing["Success %"]) == pytest.approx(100 * 2 / 3)
    assert float(sfw_crossing["PL [m]"]) == pytest.approx((8.0 + 9.0) / 2)  # successful runs only
    assert float(sfw_crossing["Time [s]"]) == pytest.approx((20.0 + 22.0) / 2)
    assert float(sfw_crossing["intimate %"]) == pytest.approx((10.0 + 0.0 + 50.0) / 3)  # all runs
    assert float(sfw_crossing["min dist [m]"]) == pytest.approx((0.9 + 1.1 + 0.1) / 3)
    dwa_passing = table[("passing", "dwa")]
    assert float(dwa_passing["Success %"]) == pytest.approx(100 * 2 / 3)
    assert float(dwa_passing["PL [m]"]) == pytest.approx(4.25)
    assert float(dwa_passing["intimate %"]) == pytest.approx(40.0)
    # no successful run: success-only cells are undefined, the others still averaged
    dwa_crossing = table[("crossing", "dwa")]
    assert float(dwa_crossing["Success %"]) == 0.0
    assert math.isnan(float(dwa_crossing["PL [m]"])) and math.isnan(float(dwa_crossing["Time [s]"]))
    assert float(dwa_crossing["intimate %"]) == pytest.approx(40.0)


def test_average_row_is_the_mean_of_episode_cells_with_an_interval(report):
    _, summary, table = report
    sfw = table[("average", "sfw")]
    # the mean over episodes of each episode's cell, not the mean over pooled runs: sfw succeeds twice in
    # "crossing" and once in "passing", so pooling the successful runs would give (8 + 9 + 5) / 3 = 7.33
    assert float(sfw["Success %"]) == pytest.approx((100 * 2 / 3 + 100 * 1 / 3) / 2)
    assert float(sfw["PL [m]"]) == pytest.approx((8.5 + 5.0) / 2)
    assert float(sfw["Time [s]"]) == pytest.approx((21.0 + 12.0) / 2)  # pooled: 18
    assert float(sfw["intimate %"]) == pytest.approx((20.0 + 10.0) / 2)
    assert float(sfw["min dist [m]"]) == pytest.approx(((0.9 + 1.1 + 0.1) / 3 + (1.5 + 0.4 + 1.3) / 3) / 2)
    dwa = table[("average", "dwa")]
    assert float(dwa["PL [m]"]) == pytest.approx(4.25)  # an episode without success is left out
    assert float(dwa["Time [s]"]) == pytest.approx(9.5)
    assert float(dwa["Success %"]) == pytest.approx((0.0 + 100 * 2 / 3) / 2)
    for row in (sfw, dwa):
        for title in ("Success %", "PL [m]", "intimate %"):
            assert float(row[f"{title} ci_low"]) <= float(row[title]) <= float(row[f"{title} ci_high"])
    assert summary["average"]["sfw"]["path_length"] == pytest.approx(6.75)
    # summary.json is keyed by metric names; the display titles are a separate map
    assert summary["columns"]["success"] == "Success %" and "Success %" not in summary["average"]["sfw"]
    lo, hi = summary["average_ci"]["sfw"]["path_length"]
    assert lo <= 6.75 <= hi
    assert summary["methods"] == ["sfw", "dwa"] and summary["episodes"] == ["crossing", "passing"]


def test_one_run_per_episode_resamples_the_episodes(tmp_path):
    """With runs=1 there is nothing to resample within an episode (the stratified interval would be
    [x, x]): the average row's interval resamples the episodes, and the table says which it did."""
    first = [i for i, r in enumerate(RUNS) if i % 3 == 0]  # run 0 of every (episode, method)
    full = _results()[0]
    one = SimpleNamespace(world="w", names=[full.names[i] for i in first], methods=[full.methods[i] for i in first],
                          runs=[0] * len(first), metrics={k: v[first] for k, v in full.metrics.items()},
                          batch=SimpleNamespace(success=full.batch.success[first],
                                                collision=full.batch.collision[first],
                                                timeout=full.batch.timeout[first]))
    cfg = SimpleNamespace(suite_name="hand", runs=1, n_boot=400, seed=0, plots=False, plot_episodes=None,
                          compare_to=None)
    write_report(cfg, [one], tmp_path, elapsed=1.0)
    table = {(r["episode"], r["method"]): r for r in csv.DictReader(open(tmp_path / "table.csv"))}
    # sfw's run 0: crossing PL 8, passing PL 5 -> the interval spans the two episodes' values
    sfw = table[("average", "sfw")]
    assert float(sfw["PL [m]"]) == pytest.approx(6.5)
    assert float(sfw["PL [m] ci_low"]) == pytest.approx(5.0) and float(sfw["PL [m] ci_high"]) == pytest.approx(8.0)
    assert "episodes resampled" in (tmp_path / "table.md").read_text()


def test_markdown_and_runs_csv(report):
    out, _, _ = report
    md = (out / "table.md").read_text()
    # success, collision (here every failure is one), time-out, then the success-only cells
    assert "| crossing | sfw | 66.67 | 33.33 | 0.00 | 21.00 | 8.50 |" in md
    assert "| crossing | dwa | 0.00 | 100.00 | 0.00 | - | - |" in md  # undefined success-only cells print as '-'
    assert "| **average** | **sfw** | 50.00 [" in md
    runs = list(csv.DictReader(open(out / "runs.csv")))
    assert len(runs) == len(RUNS)
    assert [float(r["path_length"]) for r in runs] == [r[3] for r in RUNS]
    assert [r["success"] for r in runs] == [str(r[2]) for r in RUNS]


# ------------------------------------------------------------------ sweep summary


def _job(root, name, weights, success, time_s):
    folder = root / name
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "config.yaml").write_text(yaml.safe_dump({"planner": {"weights": weights}}))
    row = {"success": success, "time_to_goal": time_s}
    (folder / "summary.json").write_text(json.dumps({"average": {"sfw": row}}))


def test_sweep_summary_ranks_by_success_then_time(tmp_path, capsys):
    _job(tmp_path, "0", [1, 0.6, 0.8, 2, 2], 50.0, 20.0)
    _job(tmp_path, "1", [1, 0.6, 0.8, 2, 3], 75.0, 30.0)
    _job(tmp_path, "2", [1, 0.6, 0.8, 2, 1], 75.0, 25.0)
    _job(tmp_path, "3", [1, 0.6, 0.8, 2, 0], 0.0, math.nan)  # no success: time undefined, ranks last
    (tmp_path / "unfinished").mkdir()
    (tmp_path / "unfinished" / "summary.json").write_text("{}")  # no .hydra config: skipped
    jobs = rank(tmp_path)
    assert [j["weights"][4] for j in jobs] == [1, 3, 2, 0]
    assert jobs[-1]["time"] == math.inf
    assert sweep_main([str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "best: static_best=[1,0.6,0.8,2,1]" in out
    assert "| [1, 0.6, 0.8, 2, 1] | 75.0 | 25.0 |" in out


def _training_job(root, name, overrides, success, ret, baseline=0.5, time=None):
    folder = root / name
    (folder / ".hydra").mkdir(parents=True)
    (folder / ".hydra" / "config.yaml").write_text(yaml.safe_dump({"seed": 0}))
    (folder / ".hydra" / "overrides.yaml").write_text(yaml.safe_dump(overrides))
    (folder / "summary.json").write_text(json.dumps({"frames": 640, "eval/success": success, "eval/return": ret,
                                                     "eval/time_to_goal": time, "baseline_sfw/success": baseline}))


def test_sweep_summary_ranks_a_training_sweep_by_validation_success_then_return(tmp_path, capsys):
    """Ties on success are broken by the return where the jobs share their reward (here: agent.lr swept), by
    the time to goal where they do not (returns of other reward coefficients are on other scales)."""
    shared = ["+experiment=smoke", "seed=0"]
    lr = tmp_path / "lr"
    _training_job(lr, "0", [*shared, "agent.lr=1e-3"], 0.5, -20.0, time=20.0)
    _training_job(lr, "1", [*shared, "agent.lr=3e-4"], 0.75, -30.0, time=15.0)
    _training_job(lr, "2", [*shared, "agent.lr=1e-4"], 0.75, -10.0, time=25.0)
    assert sweep_main([str(lr)]) == 0
    out = capsys.readouterr().out
    assert [ln for ln in out.splitlines() if ln.startswith("| agent")] == [
        "| agent.lr=1e-4 | 75.0 | -10.00 | 25.0 | 50.0 | 640 |",
        "| agent.lr=3e-4 | 75.0 | -30.00 | 15.0 | 50.0 | 640 |",
        "| agent.lr=1e-3 | 50.0 | -20.00 | 20.0 | 50.0 | 640 |"]
    assert f"best (validation): agent.lr=1e-4  ({lr / '2'})" in out and "different scales" not in out
    cs = tmp_path / "cs"
    _training_job(cs, "0_c_s=1.0", [*shared, "reward.c_s=1.0"], 0.5, -20.0, time=20.0)
    _training_job(cs, "1_c_s=2.5", [*shared, "reward.c_s=2.5"], 0.75, -30.0, time=15.0)
    _training_job(cs, "2_c_s=5.0", [*shared, "reward.c_s=5.0"], 0.75, -10.0, time=25.0)
    (cs / "3_broken" / ".hydra").mkdir(parents=True)
    (cs / "3_broken" / ".hydra" / "config.yaml").write_text("{}")
    (cs / "3_broken" / "summary.json").write_text('{"frames": 6')  # cut short: skipped, said on stderr
    assert sweep_main([str(cs)]) == 0
    captured = capsys.readouterr()
    lines = [ln for ln in captured.out.splitlines() if ln.startswith("| reward")]
    assert lines == ["| reward.c_s=2.5 | 75.0 | -30.00 | 15.0 | 50.0 | 640 |",
                     "| reward.c_s=5.0 | 75.0 | -10.00 | 25.0 | 50.0 | 640 |",
                     "| reward.c_s=1.0 | 50.0 | -20.00 | 20.0 | 50.0 | 640 |"]
    assert "broken by time to goal: the jobs differ in reward settings" in captured.out
    assert f"best (validation): reward.c_s=2.5  ({cs / '1_c_s=2.5'})" in captured.out
    assert "static_best" not in captured.out  # no evaluation jobs: no weights table
    assert "3_broken" in captured.err and "not readable JSON" in captured.err


def test_sweep_summary_refuses_bad_folders(tmp_path, capsys):
    assert sweep_main([]) == 2
    assert sweep_main([str(tmp_path / "missing")]) == 2
    assert sweep_main([str(tmp_path)]) == 2
    assert "no finished evaluation or training jobs (summary.json) found" in capsys.readouterr().err


# ------------------------------------------------------------------ policy loader

LOW, HIGH = [0.1, 0.1, 0.1, 0.5, 0.5], [1.5, 1.0, 1.0, 3.0, 3.0]


def _config(hidden=(16, 8), people=4, sectors=36) -> str:
    return yaml.safe_dump({"agent": {"hidden": list(hidden)}, "weights": {"low": LOW, "high": HIGH},
                           "env": {"people_observed": people}, "sim": {"lidar": {"sectors": sectors}}})


def _actor(hidden=(16, 8)):
    torch.manual_seed(3)
    spec = Bounded(low=torch.tensor(LOW), high=torch.tensor(HIGH), shape=(5,))
    return make_actor(59, spec, AgentConfig(hidden=list(hidden)))


def _loc(actor, obs):
    from sfw_rl.agent.sac import actor_net

    return actor_net(actor)(obs)[0]


def test_policy_round_trips_through_a_checkpoint(tmp_path):
    actor = _actor()
    run = tmp_path / "run"
    save_checkpoint(run / "checkpoints", {"actor": actor.state_dict()}, _config(), frames=123)
    obs = torch.randn(7, 59, generator=torch.Generator().manual_seed(0))
    for path in (run, run / "checkpoints", run / "checkpoints" / "latest.pt"):
        loaded = load_policy(path)
        assert not loaded.training
        assert torch.equal(_loc(loaded, obs), _loc(actor, obs))
        for (k, a), (k2, b) in zip(actor.state_dict().items(), loaded.state_dict().items(), strict=True):
            assert k == k2 and torch.equal(a, b)
    low, high = loaded.spec["action"].space.low, loaded.spec["action"].space.high
    assert low.tolist() == pytest.approx(LOW) and high.tolist() == pytest.approx(HIGH)


@pytest.mark.parametrize(("config", "state", "message"), [
    (_config(hidden=(32, 8)), "actor", "does not match the actor its config names"),  # other layer sizes
    (_config(people=3), "actor", "does not match the actor its config names"),  # other observation size
    ("agent: {}\n", "actor", "does not match the actor its config names"),  # config without the keys
    (_config(), "critic", "does not match the actor its config names"),  # no actor in the state
])
def test_mismatched_checkpoint_gives_one_line_error(tmp_path, config, state, message):
    save_checkpoint(tmp_path, {state: _actor().state_dict()}, config, frames=1)
    with pytest.raises(CheckpointError, match=message) as err:
        load_policy(tmp_path)
    assert "\n" not in str(err.value) and str(tmp_path) in str(err.value)


def test_corrupt_or_missing_checkpoint_gives_one_line_error(tmp_path):
    with pytest.raises(CheckpointError, match="no checkpoint found"):
        load_policy(tmp_path)
    (tmp_path / "latest.pt").write_bytes(b"PK\x03\x04 this is not a zip file" * 10)
    with pytest.raises(CheckpointError, match="corrupt or unreadable") as err:
        load_policy(tmp_path)
    assert "\n" not in str(err.value)
    torch.save({"something": 1}, tmp_path / "latest.pt")
    with pytest.raises(CheckpointError, match="not an sfw_rl checkpoint"):
        load_policy(tmp_path)


def test_several_policies_get_a_row_over_seeds(tmp_path):
    # the same runs with sfw / dwa renamed as two seeds of one policy. Success cells (crossing, passing):
    # seed 0 (66.67, 33.33), seed 1 (0, 66.67). Seed means 50 and 33.33 (variance 138.89, / 2 seeds = 69.44);
    # episode means over seeds 33.33 and 50 (the same 69.44 over 2 episodes): variance of the mean 138.89,
    # Satterthwaite's df = 138.89^2 / (69.44^2 + 69.44^2) = 2, t(2) = 4.303, half width 4.303 * 11.785 = 50.71
    res = _results()
    res[0].methods = ["sfw_sac@0" if m == "sfw" else "sfw_sac@1" for m in res[0].methods]
    cfg = SimpleNamespace(suite_name="hand", runs=3, n_boot=200, seed=0, plots=False, plot_episodes=None,
                          compare_to=None)
    summary = write_report(cfg, res, tmp_path, elapsed=1.0)
    m, lo, hi = summary["seeds"]["sfw_sac (2 seeds)"]["success"]
    half = 4.303 * math.sqrt(2 * (100 / 12) ** 2 / 2 + 2 * (100 / 12) ** 2 / 2)
    # the low end is cut at 0, as a rate must be
    assert m == pytest.approx(125 / 3) and lo == 0.0 and hi == pytest.approx(125 / 3 + half)
    # path length (success runs only): cells seed 0 (8.5, 5.0), seed 1 (undefined, 4.25). Seed means 6.75,
    # 4.25 (variance 3.125, / 2 = 1.5625); episode means 8.5 and 4.625 (variance 7.508, / 2 = 3.754); df =
    # 5.316^2 / (1.5625^2 + 3.754^2) = 1.71 -> 1, t(1) = 12.706
    m, lo, hi = summary["seeds"]["sfw_sac (2 seeds)"]["path_length"]
    var = 3.125 / 2 + 2 * (8.5 - 6.5625) ** 2 / 2
    half = 12.706 * math.sqrt(var)
    assert m == pytest.approx(5.5) and lo == pytest.approx(5.5 - half) and hi == pytest.approx(5.5 + half)
    # no time-out in any of the 12 runs: the exact bound, not the bootstrap's [0, 0], and over the 2 episodes
    # (an episode's runs, and its seeds, are not independent trials of the rate the row speaks of)
    assert summary["seeds"]["sfw_sac (2 seeds)"]["timeout"] == pytest.approx([0.0, 0.0, 100 * (1 - 0.025 ** (1 / 2))])
    table = {r["method"]: r for r in csv.DictReader(open(tmp_path / "table.csv")) if r["episode"] == "average"}
    assert float(table["sfw_sac (2 seeds)"]["Success %"]) == pytest.approx(125 / 3)
    assert "**sfw_sac (2 seeds)**: mean over seeds" in (tmp_path / "table.md").read_text()


def test_a_seed_with_no_defined_cell_is_left_out_of_that_column_and_the_table_says_so():
    from sfw_rl.results.report import _seed_cell, seed_rows
    from sfw_rl.results.stats import seed_episode_interval

    # three seeds on two episodes; seed 2 never succeeded, so its path length (success runs only) is undefined
    nan = math.nan
    cells = {"sfw_sac@0": [(100.0, 8.0), (50.0, 6.0)], "sfw_sac@1": [(50.0, 7.0), (100.0, 5.0)],
             "sfw_sac@2": [(0.0, nan), (0.0, nan)]}
    table = [{"episode": e, "method": m, "Success %": v[0], "PL [m]": v[1]}
             for m, vs in cells.items() for e, v in zip(("e1", "e2"), vs, strict=True)]
    averages = [{"method": m, "runs": 4} for m in cells]
    (row,) = seed_rows(averages, table, ["Success %", "PL [m]"])
    assert row["method"] == "sfw_sac (3 seeds)" and row["seeds"] == 3
    assert (row["Success % seeds"], row["PL [m] seeds"]) == (3, 2)
    assert row["PL [m]"] == pytest.approx(6.5)  # the two seeds with a path: (8 + 6) / 2 and (7 + 5) / 2
    assert (row["PL [m]"], *row["PL [m] CI"]) == pytest.approx(seed_episode_interval([[8.0, 6.0], [7.0, 5.0]]))
    assert _seed_cell(row, "PL [m]").endswith(" (2 of 3 seeds)")
    assert "seeds)" not in _seed_cell(row, "Success %")


def test_a_rate_with_no_event_gets_the_exact_bound(report):
    _, summary, _ = report
    # no run of RUNS times out: 0 of 6 runs per method, upper bound 1 - 0.025^(1/6) = 45.9%
    for method in ("sfw", "dwa"):
        assert summary["average"][method]["timeout"] == 0.0
        assert summary["average_ci"][method]["timeout"] == pytest.approx([0.0, 100 * (1 - 0.025 ** (1 / 6))])
    # a rate with events keeps its bootstrap interval
    assert summary["average_ci"]["sfw"]["success"][1] < 100.0
    # and every rate's interval stays within [0, 100] (the few-run widening can pass the ends)
    for method, cis in summary["average_ci"].items():
        for key in ("success", "collision", "timeout", "proxemics_intimate"):
            assert 0.0 <= cis[key][0] <= cis[key][1] <= 100.0, (method, key)


def test_the_same_episode_name_in_two_worlds_is_two_episodes(tmp_path):
    a, b = _results()[0], _results()[0]
    b.world = "v"
    b.metrics["path_length"] = b.metrics["path_length"] + 100.0
    cfg = SimpleNamespace(suite_name="hand", runs=3, n_boot=50, seed=0, plots=False, plot_episodes=None,
                          compare_to=None)
    summary = write_report(cfg, [a, b], tmp_path, elapsed=1.0)
    assert summary["episodes"] == ["w/crossing", "w/passing", "v/crossing", "v/passing"]
    table = {(r["episode"], r["method"]): r for r in csv.DictReader(open(tmp_path / "table.csv"))}
    assert float(table[("w/crossing", "sfw")]["PL [m]"]) == pytest.approx(8.5)
    assert float(table[("v/crossing", "sfw")]["PL [m]"]) == pytest.approx(108.5)
    assert float(table[("average", "sfw")]["PL [m]"]) == pytest.approx((8.5 + 5.0 + 108.5 + 105.0) / 4)


def test_summaries_are_strict_json():
    from sfw_rl.results.metrics import json_safe

    got = json_safe({"a": math.nan, "b": [1.0, math.inf, {"c": -math.inf}], "d": "x", "e": 2, "f": (0.5,)})
    assert got == {"a": None, "b": [1.0, None, {"c": None}], "d": "x", "e": 2, "f": [0.5]}
    json.loads(json.dumps(got), parse_constant=lambda c: pytest.fail(f"non-strict JSON constant {c}"))


# ------------------------------------------------------------------ paired differences


def test_paired_difference_to_a_reference_method(tmp_path):
    """compare_to=dwa on RUNS: sfw - dwa run by run, per episode, then over the two episodes (by hand:
    success crossing (1-0, 1-0, 0-0) -> +2/3, passing (1-1, 0-1, 0-0) -> -1/3; intimate % crossing
    (-30, -60, +30) -> -20, passing (-25, +25, -90) -> -30); the interval resamples the two episodes."""
    cfg = SimpleNamespace(suite_name="hand", runs=3, n_boot=400, seed=0, plots=False, plot_episodes=None,
                          compare_to="dwa")
    summary = write_report(cfg, _results(), tmp_path, elapsed=1.0)
    paired = summary["paired"]
    assert paired["reference"] == "dwa" and set(paired["methods"]) == {"sfw"} and paired["seeds"] == {}
    mean, low, high = paired["methods"]["sfw"]["success"]
    assert mean == pytest.approx(100 * (2 / 3 - 1 / 3) / 2)
    assert (low, high) == (pytest.approx(-100 / 3), pytest.approx(200 / 3))  # both episodes drawn twice
    assert paired["methods"]["sfw"]["proxemics_intimate"][0] == pytest.approx(-25.0)
    assert paired["methods"]["sfw"]["collision"][0] == pytest.approx(-mean)  # collision = not success here
    md = (tmp_path / "table.md").read_text()
    assert "**Paired difference to dwa**" in md and "| sfw | +16.67 [-33.33, +66.67] |" in md
    assert json.loads((tmp_path / "summary.json").read_text())["paired"]["methods"]["sfw"]["success"][0] == \
        pytest.approx(mean)


def _row(world, episode, method, run, success, dist=1.0):
    return {"world": world, "episode": episode, "method": method, "run": run, "success": success,
            "min_dist_people": dist}


def test_paired_runs_are_matched_by_world_episode_and_run():
    """A run counts only where both methods have it with a defined value; the same episode name in two
    worlds is two episodes; an episode with no pair left is dropped; an unknown reference is refused."""
    from sfw_rl.results.paired import episode_differences, paired_differences

    rows = [_row("a", "e", "ref", 0, False), _row("a", "e", "m", 0, True),          # +1
            _row("a", "e", "ref", 1, True), _row("a", "e", "m", 1, True),           # 0
            _row("a", "e", "m", 2, False),                                          # no partner: dropped
            _row("b", "e", "ref", 0, True), _row("b", "e", "m", 0, False),          # another world: -1
            _row("b", "f", "ref", 0, True, math.nan), _row("b", "f", "m", 0, True)]  # NaN distance: dropped
    keys = [("success", 100.0), ("min_dist_people", 1.0)]
    per_episode = episode_differences(rows, "ref", keys)
    assert per_episode["m"]["success"] == pytest.approx({("a", "e"): 50.0, ("b", "e"): -100.0, ("b", "f"): 0.0})
    d = paired_differences(per_episode, n_boot=100, seed=0)["m"]
    assert d["success"][0] == pytest.approx((50.0 - 100.0 + 0.0) / 3)  # episodes a/e, b/e, b/f
    assert d["min_dist_people"][0] == pytest.approx(0.0)  # a/e and b/e only: b/f has no defined pair
    with pytest.raises(ValueError, match=r"^compare_to: 'nope' was not evaluated \(methods: ref, m\)$"):
        episode_differences(rows, "nope", keys)


def test_seed_rows_of_a_paired_difference_count_seeds_and_episodes():
    from sfw_rl.results.paired import seed_differences
    from sfw_rl.results.stats import seed_episode_interval

    e1, e2 = ("w", "e1"), ("w", "e2")
    diffs = {"sfw_sac@0": {"success": {e1: 1.0, e2: 3.0}}, "sfw_sac@1": {"success": {e1: 3.0, e2: 5.0}},
             "sfw_sac@2": {"success": {e1: 5.0, e2: 7.0}}, "dwa": {"success": {e1: -5.0, e2: -5.0}}}
    seeds = seed_differences(diffs, ["success"])
    assert set(seeds) == {"sfw_sac (3 seeds)"}
    # the hand case of tests/test_stats.py: mean 4, half width 4.303 * sqrt(4 / 3 + 1)
    half = 4.303 * math.sqrt(4 / 3 + 1)
    assert seeds["sfw_sac (3 seeds)"]["success"] == pytest.approx((4.0, 4.0 - half, 4.0 + half))
    # an episode one seed lacks is a NaN cell of that seed
    diffs["sfw_sac@2"]["success"] = {e1: 5.0}
    assert seed_differences(diffs, ["success"])["sfw_sac (3 seeds)"]["success"] == pytest.approx(
        seed_episode_interval([[1.0, 3.0], [3.0, 5.0], [5.0, math.nan]]))
    assert seed_differences({"sfw_sac@0": {"success": {e1: 1.0}}}, ["success"]) == {}  # one seed: no row


@pytest.mark.parametrize("compare_to, checkpoints, message", [
    ("sfw", [], "compare_to: 'sfw' is not one of the evaluated methods (dwa, static_best)"),
    ("sfw_sac", ["a", "b"], "compare_to: sfw_sac runs once per checkpoint here; name one of sfw_sac@0 ... sfw_sac@1"),
    ("sfw_sac@2", ["a", "b"], "compare_to: sfw_sac runs once per checkpoint here; name one of sfw_sac@0 ... sfw_sac@1"),
    ("dwa@0", [], "compare_to: 'dwa@0': only sfw_sac with several checkpoints is run as <method>@<i>"),
])
def test_compare_to_must_name_an_evaluated_method(compare_to, checkpoints, message):
    from sfw_rl.config import EvaluateConfig

    methods = ["dwa", "static_best", *(["sfw_sac"] if checkpoints else [])]
    cfg = EvaluateConfig(methods=methods, checkpoints=checkpoints, compare_to=compare_to)
    with pytest.raises(ValueError) as e:
        cfg.validate_compare_to()
    assert str(e.value) == message
    EvaluateConfig(methods=methods, checkpoints=checkpoints, compare_to="static_best").validate_compare_to()
