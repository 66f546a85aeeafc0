# @package _global_
# The paper's 12 test episodes: 1-6 in the training world, 7-12 in the unseen second world.
defaults:
  - override /scenario: paper
suite_name: paper
plot_episodes: [ep02, ep03, ep07, ep10]
