# @package _global_
# Under a minute on 2 cores: trains a few hundred frames on the default world, checkpoints, evaluates.
name: smoke
env: {batch_size: 4}
agent: {hidden: [64, 64], batch_size: 32, updates_per_batch: 2, warmup_frames: 64}
collector: {frames_per_batch: 32, total_frames: 128}
evaluation: {scenarios: [crossing, passing], runs: 1, every_frames: 64}
checkpoint_every_frames: 64
logger: {progress: false}
