"""Learning curves read from a run's checkpoint history, and the policy analysis' per-cycle features and
bins, on hand-made data."""

import json
import math

import numpy as np
import pytest
import torch

from sfw_rl.analysis import binned, cycle_features
from sfw_rl.analysis import main as analysis_main
from sfw_rl.curves import main as curves_main
from sfw_rl.curves import run_curve
from sfw_rl.envs.trace import EpisodeTrace
from sfw_rl.runs.checkpoint import CheckpointError, save_checkpoint


def _run(tmp_path, name, history, baseline=None):
    run = tmp_path / name
    save_checkpoint(run / "checkpoints", {"history": json.dumps(history)}, "", history[-1]["frames"])
    if baseline is not None:
        (run / "summary.json").write_text(json.dumps({"baseline_sfw/success": baseline}))
    return run


def test_curve_keeps_one_point_per_frame_count_and_the_baseline(tmp_path):
    hist = [{"frames": 0, "eval/success": 0.5}, {"frames": 256, "train/reward": 1.0},
            {"frames": 512, "eval/success": 0.6}, {"frames": 512, "eval/success": 0.7}]
    frames, values, base = run_curve(_run(tmp_path, "a", hist, 0.55))
    assert frames.tolist() == [0, 512] and values.tolist() == [0.5, 0.7] and base == 0.55
    b = _run(tmp_path, "b", [{"frames": 0, "eval/success": 0.4}, {"frames": 512, "eval/success": 0.9}])
    assert curves_main([str(tmp_path / "a"), str(b), "--out", str(tmp_path / "lc.png")]) == 0
    assert (tmp_path / "lc.png").stat().st_size > 1000
    with pytest.raises(CheckpointError, match="no checkpoints"):
        run_curve(tmp_path / "nothing")
    with pytest.raises(CheckpointError, match="no 'eval/success'"):
        run_curve(_run(tmp_path, "c", [{"frames": 1, "train/reward": 0.0}]))


def test_returns_are_plotted_as_they_are_and_each_run_keeps_its_own_baseline(tmp_path, monkeypatch):
    """--key eval/return: no x100 and no '%' (those are for rates); runs whose static baselines differ (a
    sweep over reward terms) get one baseline line each instead of their mean."""
    import sfw_rl.curves as curves

    figures = []
    monkeypatch.setattr(curves.plt, "close", figures.append)
    a = _run(tmp_path, "a", [{"frames": 0, "eval/return": -9.5}, {"frames": 512, "eval/return": -8.0}])
    b = _run(tmp_path, "b", [{"frames": 0, "eval/return": -40.0}, {"frames": 512, "eval/return": -30.0}])
    for run, base in ((a, -9.0), (b, -39.0)):
        (run / "summary.json").write_text(json.dumps({"baseline_sfw/return": base}))
    curves.plot_curves([a, b], tmp_path / "r.png", key="eval/return", labels=["a", "b"])
    ax = figures[-1].axes[0]
    assert ax.get_ylabel() == "return (validation)"
    lines = {ln.get_label(): [float(y) for y in ln.get_ydata()] for ln in ax.get_lines()}
    assert lines["a"] == [-9.5, -8.0] and lines["b"] == [-40.0, -30.0]
    assert lines["mean of 2"] == [-24.75, -19.0]
    assert lines["a: static weights"] == [-9.0, -9.0] and lines["b: static weights"] == [-39.0, -39.0]
    # success: in %, and one shared baseline line when every run measured the same one
    c = _run(tmp_path, "c", [{"frames": 0, "eval/success": 0.25}], baseline=0.5)
    d = _run(tmp_path, "d", [{"frames": 0, "eval/success": 0.75}], baseline=0.5)
    curves.plot_curves([c, d], tmp_path / "s.png", labels=["c", "d"])
    ax = figures[-1].axes[0]
    assert ax.get_ylabel() == "success % (validation)"
    lines = {ln.get_label(): [float(y) for y in ln.get_ydata()] for ln in ax.get_lines()}
    assert lines["c"] == [25.0] and lines["static weights (baseline)"] == [50.0, 50.0]
    with pytest.raises(CheckpointError, match=r"no 'eval/bogus' \(it has eval/success\)$"):
        run_curve(c, "eval/bogus")


def test_curves_bad_input(tmp_path, capsys):
    """A damaged summary.json costs only the baseline line; an actor-only checkpoint, a label count that
    does not match the runs: one line each; an --out without a suffix gets the .png matplotlib writes, and an
    --out folder the default name inside it."""
    run = _run(tmp_path, "a", [{"frames": 0, "eval/success": 0.5}])
    (run / "summary.json").write_text('{"baseline_sfw/success": 0.5')  # cut short
    assert run_curve(run)[2] is None
    assert capsys.readouterr().err == (f"curves: {run / 'summary.json'}: baseline_sfw/success is not a number "
                                       "(unreadable); plotted without the baseline\n")
    (run / "summary.json").write_text('{"baseline_sfw/success": "high"}')
    assert run_curve(run)[2] is None and "(high)" in capsys.readouterr().err
    assert curves_main([str(run), "--out", str(tmp_path / "lc")]) == 0
    assert (tmp_path / "lc.png").is_file() and capsys.readouterr().out.strip().endswith(f"plot: {tmp_path / 'lc.png'}")
    (tmp_path / "plots").mkdir()  # a folder: the plot goes inside it, not beside it
    assert curves_main([str(run), "--out", str(tmp_path / "plots")]) == 0
    assert (tmp_path / "plots" / "learning_curve.png").is_file() and not (tmp_path / "plots.png").exists()
    assert curves_main([str(run), "--out", f"{tmp_path / 'new'}/"]) == 0  # a folder not made yet: made
    assert (tmp_path / "new" / "learning_curve.png").is_file() and not (tmp_path / "new.png").exists()
    with pytest.raises(SystemExit):
        curves_main([str(run), str(run), "--labels", "one"])
    assert "--labels: 1 labels for 2 runs" in capsys.readouterr().err
    actor_only = tmp_path / "b"
    save_checkpoint(actor_only / "checkpoints", {"actor": {}}, "", 0)
    with pytest.raises(CheckpointError, match=r"latest\.pt: holds no evaluation history \(not a trainer checkpoint\)$"):
        run_curve(actor_only)


def test_analysis_with_an_unknown_scenario_group_is_one_line(capsys):
    assert analysis_main(["models/sfw_sac_default/best.pt", "--scenario", "nonexistent"]) == 2
    assert capsys.readouterr().err == ("analysis: --scenario nonexistent: In 'evaluate': Could not find "
                                       "'scenario/nonexistent'\n")


def test_cycle_features_take_the_env_stall_clock_and_the_closest_person():
    # 1 row, 5 cycles; the env's stall clock 0, 0.1, 0.2, 0, 0.1 (test_env checks how the env counts it)
    t, b = 5, 1
    stalled = torch.tensor([0.0, 0.1, 0.2, 0.0, 0.1]).view(t, b)
    pose = torch.zeros(t, b, 3)
    people = torch.tensor([[3.0, 4.0], [1.0, 0.0]]).expand(t, b, 2, 2).clone()  # 5 m and 1 m away
    mask = torch.tensor([True, True]).expand(t, b, 2).clone()
    mask[2:, :, 1] = False  # the near one leaves from cycle 2: closest 1, 1, 5, 5, 5
    weights = torch.arange(t * 5, dtype=torch.float32).view(t, b, 5)
    active = torch.tensor([True, True, True, True, False]).view(t, b)
    zeros = torch.zeros(t, b)
    trace = EpisodeTrace(t=zeros, pose=pose, vel=zeros, cmd=zeros, people_pos=people, people_vel=people,
                         people_mask=mask, weights=weights, costs=weights, social_work=zeros, lidar=zeros,
                         active=active, collided_wall=active, stalled=stalled, recovery_event=zeros.long(), rewards={})
    f = cycle_features(trace)
    assert f["stalled"].tolist() == pytest.approx([0.0, 0.1, 0.2, 0.0])  # the inactive last cycle is left out
    assert f["closest"].tolist() == pytest.approx([1.0, 1.0, 5.0, 5.0])
    assert f["weights"].shape == (4, 5) and f["weights"][3, 0] == 15.0


def test_bins_are_half_open_and_the_last_one_takes_the_rest():
    w = np.array([[1.0] * 5, [3.0] * 5, [5.0] * 5, [7.0] * 5])
    key = np.array([0.5, 1.0, 2.5, math.inf])
    out = binned(w, key, (0.0, 1.0, 3.0, math.inf))
    assert [(label, n) for label, n, _ in out] == [("0-1", 1), ("1-3", 2), (">= 3", 1)]
    assert out[1][2].tolist() == [4.0] * 5 and out[2][2].tolist() == [7.0] * 5
