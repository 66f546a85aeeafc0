# The paper's 12 test episodes: 1-6 in its training world, 7-12 in the unseen test world.
# Schema: sfw_rl.worlds.ScenarioConfig (docs/worlds.md).
source: named
world: paper_train
episodes:
  - {world: paper_train, scenario: ep01}
  - {world: paper_train, scenario: ep02}
  - {world: paper_train, scenario: ep03}
  - {world: paper_train, scenario: ep04}
  - {world: paper_train, scenario: ep05}
  - {world: paper_train, scenario: ep06}
  - {world: paper_test, scenario: ep07}
  - {world: paper_test, scenario: ep08}
  - {world: paper_test, scenario: ep09}
  - {world: paper_test, scenario: ep10}
  - {world: paper_test, scenario: ep11}
  - {world: paper_test, scenario: ep12}
