"""The learner-side benchmarks run and report what the README tables quote (no timing is asserted)."""

from sfw_rl.bench import bench_checkpoint, bench_sac


def test_bench_sac_rows():
    rows = bench_sac(batch_sizes=(8,), min_time=0.06, impls=("sacloss", "eager", "bfloat16"))
    assert [(r["impl"], r["batch"]) for r in rows] == [("sacloss", 8), ("eager", 8), ("bfloat16", 8)]
    assert all(r["updates_per_s"] > 0 and r["updates_per_cpu_s"] > 0 for r in rows)


def test_bench_checkpoint_rows(tmp_path, monkeypatch):
    monkeypatch.setenv("SFW_BENCH_TMP", str(tmp_path))
    (row,) = bench_checkpoint(sizes=(2000,), interval=100, obs=4)
    assert row["transitions"] == 2000 and row["memmap_s"] >= 0 and row["dumps_s"] >= 0
