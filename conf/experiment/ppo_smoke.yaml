# @package _global_
# The smoke run (under a minute) with PPO instead of SAC: two 32-frame batches, two epochs each.
defaults:
  - smoke
  - override /agent: ppo
name: ppo_smoke
agent: {ppo: {epochs: 2, minibatch_size: 16}}
