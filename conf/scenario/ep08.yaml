# Test episode 08 of the paper: python -m sfw_rl.evaluate scenario=ep08
source: named
world: paper_test
episodes:
  - {world: paper_test, scenario: ep08}
