# @package _global_
# sac_default's scenarios, weight ranges, frames and evaluation with PPO as the learner (docs/algorithms.md).
# PPO learns on-policy: synchronous collectors and long batches (32 rows x 64 agent steps = 32 s of driving
# per row), 10 epochs of 256-row minibatches each; n-step returns and the replay settings do not apply.
defaults:
  - sac_default
  - override /agent: ppo
name: ppo_default
agent: {n_steps: 1}
collector: {kind: multi_sync, frames_per_batch: 2048}
