# Test episode 11 of the paper: python -m sfw_rl.evaluate scenario=ep11
source: named
world: paper_test
episodes:
  - {world: paper_test, scenario: ep11}
