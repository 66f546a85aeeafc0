# @package _global_
# sac_default at full strength: update-to-data ratio 1 (one SAC update per collected frame, as the paper's
# code trains) over 300k frames. The learner is the bottleneck at ratio 1, so it gets a core of its own:
# one async collector worker with all 32 rows on the other (bench train: README "Benchmarks").
defaults:
  - sac_default
name: sac_ratio1
agent:
  updates_per_batch: 256  # = collector.frames_per_batch: ratio 1
  # the whole update compiled into one graph: ~1.2-1.5x eager's updates/s at batch 256 on the 2-core Zen 5 VM
  # (docs/benchmark-log.md, 2026-12-25); ~5-40 s of compilation once. On a CPU with bfloat16 matmuls
  # (AVX512-BF16, AMX) agent.matmul_dtype=bfloat16 adds ~1.2-1.4x (emulated on AVX2: far slower)
  compile: true
collector: {kind: multi_async, workers: 1, frames_per_batch: 256, total_frames: 300000}
# the evaluations in a process of their own, one thread, in the collector's idle time: the learner never
# waits for them (40k-frame runs, three pairs: 56-82 s shorter, docs/benchmark-log.md); same metrics
evaluation: {background: true, threads: 1}
