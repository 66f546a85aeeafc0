# Every scenario of the small default world (worlds/default.yaml), for quick runs and smoke tests.
# Schema: sfw_rl.worlds.ScenarioConfig (docs/worlds.md).
source: named
world: default
episodes: []
