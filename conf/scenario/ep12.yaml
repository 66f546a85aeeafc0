# Test episode 12 of the paper: python -m sfw_rl.evaluate scenario=ep12
source: named
world: paper_test
episodes:
  - {world: paper_test, scenario: ep12}
