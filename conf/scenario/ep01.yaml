# Test episode 01 of the paper: python -m sfw_rl.evaluate scenario=ep01
source: named
world: paper_train
episodes:
  - {world: paper_train, scenario: ep01}
