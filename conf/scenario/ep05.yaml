# Test episode 05 of the paper: python -m sfw_rl.evaluate scenario=ep05
source: named
world: paper_train
episodes:
  - {world: paper_train, scenario: ep05}
