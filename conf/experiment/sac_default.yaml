# @package _global_
# The default experiment (`make train`): SFW-SAC on generated scenarios of the paper's training world,
# evaluated during training on the 64-scenario validation set (never on the test episodes) against the
# best static weights, with the action ranges centred on those weights (conf/weights/centred.yaml).
# About 13 min on 2 cores (README "Training"): two async collector workers beside the learner, compiled
# planner rollout.
defaults:
  - override /scenario: train
  - override /weights: centred
name: sac_default
env: {batch_size: 32}  # 2 collector workers x 16 rows
planner: {compile: true}  # ~3x the planner's eager rate; each process compiles once (~15-60 s)
agent:
  batch_size: 256
  updates_per_batch: 64  # update-to-data ratio 0.25
  n_steps: 3  # a stall is decided seconds before it is scored
  warmup_frames: 4000
  random_prob: 0.3
  random_decay_frames: 20000
collector: {kind: multi_async, frames_per_batch: 256, total_frames: 80000}  # learner and collectors overlap
# evaluations on the training process's one thread: 2 threads are ~11% faster on a quiet machine and 2.4x
# slower when another process holds a core (sfw_rl/config.py, TrainingEvalConfig.threads)
evaluation: {every_frames: 20000}
checkpoint_every_frames: 10000
