"""The learner-side benchmarks run and report what the README tables quote (no timing is asserted)."""

import pytest
import torch
from torch.utils.flop_counter import FlopCounterMode
from torchrl.data import Bounded

from sfw_rl.agent.config import AgentConfig
from sfw_rl.agent.sac import SAC, Learner, make_actor
from sfw_rl.bench import bench_checkpoint, bench_sac
from sfw_rl.bench.sac import update_gemm_flops


def test_bench_sac_rows():
    rows = bench_sac(batch_sizes=(8,), min_time=0.06, impls=("sacloss", "eager", "bfloat16"))
    assert [(r["impl"], r["batch"]) for r in rows] == [("sacloss", 8), ("eager", 8), ("bfloat16", 8)]
    assert all(r["updates_per_s"] > 0 and r["updates_per_cpu_s"] > 0 for r in rows)
    # the roofline: default networks at batch 8 = 8 x 2,542,080 matmul flops; ceiling = rate / flops
    assert all(r["gemm_gflop_per_update"] == pytest.approx(8 * 2_542_080 / 1e9) for r in rows)
    for r in rows:  # each row against the matmul rate measured just before it
        fp32 = r["gemm_gflops_float32"] * 1e9
        assert r["gemm_gflops"] > 0 and fp32 > 0
        assert r["of_ceiling"] == pytest.approx(r["updates_per_s"] / r["ceiling_updates_per_s"])
        if r["impl"] != "bfloat16":
            assert r["gemm_gflops"] * 1e9 == fp32
            assert r["ceiling_updates_per_s"] == pytest.approx(fp32 / (8 * 2_542_080))
        else:  # hidden layers at the bfloat16 rate, the float32 output layers (8 x 26,624 flops) at float32's
            seconds = (8 * (2_542_080 - 26_624)) / (r["gemm_gflops"] * 1e9) + 8 * 26_624 / fp32
            assert r["ceiling_updates_per_s"] == pytest.approx(1 / seconds)


def test_update_flops_formula_equals_what_torch_counts_in_a_learner_step():
    """The roofline's flop count, from layer sizes alone, against torch's FlopCounterMode over one real
    update (forward and backward of every network); the default networks at batch 256: 0.651 GFLOP."""
    assert update_gemm_flops(59, 5, [256, 256], 256) == 650_772_480
    assert update_gemm_flops(59, 5, [256, 256], 256, output_layers_only=True) == 256 * 26_624
    spec = Bounded(low=torch.full((5,), 0.1), high=torch.full((5,), 1.5), shape=(5,))
    for hidden, obs, bs in [([16, 8], 7, 4), ([32], 3, 5)]:
        cfg = AgentConfig(hidden=hidden)
        learner = Learner(SAC(make_actor(obs, spec, cfg), obs, 5, cfg), cfg)
        batch = {"observation": torch.randn(bs, obs), "action": spec.rand((bs,)), "reward": torch.randn(bs),
                 "next_observation": torch.randn(bs, obs), "terminated": torch.tensor([True] + [False] * (bs - 1)),
                 "discount": torch.full((bs,), 0.99)}
        with FlopCounterMode(display=False) as counter:
            learner.step(batch)
        assert counter.get_total_flops() == update_gemm_flops(obs, 5, hidden, bs)


def test_bench_checkpoint_rows(tmp_path, monkeypatch):
    monkeypatch.setenv("SFW_BENCH_TMP", str(tmp_path))
    (row,) = bench_checkpoint(sizes=(2000,), interval=100, obs=4)
    assert row["transitions"] == 2000 and row["memmap_s"] >= 0 and row["dumps_s"] >= 0


def test_training_projection_and_its_floors():
    """bench train's projection of a long run from the measured pieces (hand-computed numbers): 300k
    frames at ratio 1, 4k warm-up frames at 100 frames/s, 50 frames/s while learning, 20 ms updates, one
    collector worker, 16 evaluations of 30 s, a 30 s baseline, 31 checkpoints of 0.1 s, 100 s start-up."""
    from sfw_rl.bench.train import RunCosts, project_run

    costs = RunCosts(startup_s=100.0, warmup_frames_per_s=100.0, frames_per_s=50.0, update_s=0.02, workers=1,
                     eval_s=30.0, baseline_s=30.0, checkpoint_s=0.1)
    out = project_run(costs, 300_000, 4_000, 1.0, evals=16, ckpts=31, baseline=True, cores=2)
    fixed = 100 + 40 + 16 * 30 + 30 + 3.1  # start-up, warm-up, evaluations, baseline, checkpoints: 653.1 s
    assert out["projected_wall_min"] == pytest.approx((fixed + 296_000 / 50) / 60)  # 109.55 min
    assert out["learner_floor_min"] == pytest.approx((fixed + 296_000 * 0.02) / 60)  # 109.55: learner-bound
    assert out["cores_floor_min"] == pytest.approx((fixed + (5920 + 2960) / 2) / 60)  # 84.9: both cores busy
    # evaluation.background at best: 15 periodic evaluations and the baseline off the learner's path, the final
    # one still waited for
    assert out["background_min"] == pytest.approx((fixed - 15 * 30 - 30 + 296_000 / 50) / 60)  # 101.55 min
    # no baseline, ratio 0.25: a quarter of the update time, the same collection
    out = project_run(costs, 300_000, 4_000, 0.25, evals=16, ckpts=31, baseline=False, cores=2)
    assert out["learner_floor_min"] == pytest.approx((fixed - 30 + 1480) / 60)


def test_benchmarks_name_the_cpu_generation(tmp_path):
    """A VM's generic model name gets its family and model numbers (the first processor's), and the
    report carries torch's vector instruction set."""
    from sfw_rl.bench.common import cpu_model, machine

    info = tmp_path / "cpuinfo"
    info.write_text("processor\t: 0\nvendor_id\t: AuthenticAMD\ncpu family\t: 23\nmodel\t\t: 49\n"
                    "model name\t: AMD EPYC\n\nprocessor\t: 1\ncpu family\t: 25\nmodel\t\t: 1\nmodel name\t: other\n")
    assert cpu_model(str(info)) == "AMD EPYC (family 23, model 49)"
    assert cpu_model(str(tmp_path / "missing"))  # falls back to the platform's name
    assert machine()["cpu_capability"] == torch.backends.cpu.get_cpu_capability()


def test_training_startup_excludes_what_follows_the_loop():
    """Start-up = before the loop's clock + its first batch; a final evaluation after the last batch (in the
    whole wall time and the loop's) changes nothing."""
    from sfw_rl.bench.train import startup_seconds

    assert startup_seconds(wall=130.0, loop_wall=100.0, first_batch_s=12.0) == pytest.approx(42.0)
    assert startup_seconds(wall=130.0 + 58.0, loop_wall=100.0 + 58.0, first_batch_s=12.0) == pytest.approx(42.0)


def test_bench_train_refuses_a_bad_override_in_one_line(capsys):
    """As the training app: a key the schema lacks is refused before anything is built or timed."""
    from sfw_rl.bench.__main__ import main

    with pytest.raises(SystemExit) as stop:
        main(["train", "--frames", "512", "--override", "+agent.lr_actr=1"])
    assert stop.value.code == 2
    assert capsys.readouterr().err == ("bench train: --override: agent.lr_actr: unknown key (the config's schema has "
                                       "no such setting, so nothing would read it); did you mean agent.lr?\n")
