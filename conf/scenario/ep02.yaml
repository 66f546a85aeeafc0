# Test episode 02 of the paper: python -m sfw_rl.evaluate scenario=ep02
source: named
world: paper_train
episodes:
  - {world: paper_train, scenario: ep02}
