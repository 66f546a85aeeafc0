# Test episode 06 of the paper: python -m sfw_rl.evaluate scenario=ep06
source: named
world: paper_train
episodes:
  - {world: paper_train, scenario: ep06}
