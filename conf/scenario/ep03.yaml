# Test episode 03 of the paper: python -m sfw_rl.evaluate scenario=ep03
source: named
world: paper_train
episodes:
  - {world: paper_train, scenario: ep03}
