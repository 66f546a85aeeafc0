# Test episode 04 of the paper: python -m sfw_rl.evaluate scenario=ep04
source: named
world: paper_train
episodes:
  - {world: paper_train, scenario: ep04}
