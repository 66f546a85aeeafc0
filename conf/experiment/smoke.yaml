# @package _global_
# Under a minute on 2 cores: trains a few hundred frames on the default world, checkpoints, evaluates.
defaults:
  - override /scenario: default
name: smoke
env: {batch_size: 4}
agent: {hidden: [64, 64], batch_size: 32, updates_per_batch: 2, warmup_frames: 64}
collector: {frames_per_batch: 32, total_frames: 128}
evaluation:
  episodes: [{world: default, scenario: crossing}, {world: default, scenario: passing}]
  runs: 1
  every_frames: 64
  max_agent_steps: 30
checkpoint_every_frames: 64
logger: {progress: false}
