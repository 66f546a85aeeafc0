# @package _global_
# sac_default's recipe (scenarios, weight ranges, frames, collectors, update ratio, n-step, exploration
# schedule, evaluation) with TD3 as the learner: the like-with-like comparison of docs/algorithms.md.
defaults:
  - sac_default
  - override /agent: td3
name: td3_default
