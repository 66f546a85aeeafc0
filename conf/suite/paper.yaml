# The paper's 12 test episodes: 1-6 in the training world, 7-12 in the unseen second world.
name: paper
entries:
  - world: paper_train
    scenarios: [ep01, ep02, ep03, ep04, ep05, ep06]
  - world: paper_test
    scenarios: [ep07, ep08, ep09, ep10, ep11, ep12]
plot_episodes: [ep02, ep03, ep07, ep10]
