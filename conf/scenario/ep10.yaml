# Test episode 10 of the paper: python -m sfw_rl.evaluate scenario=ep10
source: named
world: paper_test
episodes:
  - {world: paper_test, scenario: ep10}
