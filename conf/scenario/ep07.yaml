# Test episode 07 of the paper: python -m sfw_rl.evaluate scenario=ep07
source: named
world: paper_test
episodes:
  - {world: paper_test, scenario: ep07}
