# One scenario of the default world: python -m sfw_rl.evaluate scenario=to_north
source: named
world: default
episodes:
  - {world: default, scenario: to_north}
