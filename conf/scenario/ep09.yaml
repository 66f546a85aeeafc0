# Test episode 09 of the paper: python -m sfw_rl.evaluate scenario=ep09
source: named
world: paper_test
episodes:
  - {world: paper_test, scenario: ep09}
