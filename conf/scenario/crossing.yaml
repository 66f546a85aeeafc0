# One scenario of the default world: python -m sfw_rl.evaluate scenario=crossing
source: named
world: default
episodes:
  - {world: default, scenario: crossing}
