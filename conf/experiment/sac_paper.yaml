# @package _global_
# The paper's (official code's) SAC settings at full length: lr 2e-4, fixed alpha 0.2, tau 5e-3,
# batch 32, 10k random warm-up frames, 1e6 buffer. Hours on 2 cores; meant for a bigger machine or a GPU.
defaults:
  - override /scenario: train
name: sac_paper
env: {batch_size: 32}
agent:
  lr: 2.0e-4
  alpha_init: 0.2
  fixed_alpha: true
  tau: 0.005
  batch_size: 32
  buffer_size: 1000000
  updates_per_batch: 256
  warmup_frames: 10000
  random_prob: 0.5
  random_decay_frames: 100000
collector: {frames_per_batch: 256, total_frames: 500000}
evaluation:
  runs: 3
  every_frames: 50000
checkpoint_every_frames: 25000
