# @package _global_
# The default experiment (`make train`): SFW-SAC on generated scenarios of the paper's training world,
# evaluated on its held-out test episodes 1-6 against the static SFW weights. About 15 min on 2 cores
# (README "Training"): two async collector workers beside the learner, compiled planner rollout.
defaults:
  - override /scenario: train
name: sac_default
env: {batch_size: 32}  # 2 collector workers x 16 rows
planner: {compile: true}  # ~3x the planner's eager rate; each process compiles once (~15-60 s)
agent:
  batch_size: 256
  updates_per_batch: 32
  warmup_frames: 4000
  random_prob: 0.3
  random_decay_frames: 20000
collector: {kind: multi_async, frames_per_batch: 256, total_frames: 80000}  # learner and collectors overlap
evaluation:
  episodes:
    - {world: paper_train, scenario: ep01}
    - {world: paper_train, scenario: ep02}
    - {world: paper_train, scenario: ep03}
    - {world: paper_train, scenario: ep04}
    - {world: paper_train, scenario: ep05}
    - {world: paper_train, scenario: ep06}
  runs: 2
  every_frames: 20000
checkpoint_every_frames: 10000
