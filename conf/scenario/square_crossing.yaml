# The crowd-navigation field's square-crossing benchmark (CrowdNav): each person walks from a random point
# of one half of a square to a random point of the other half; the robot crosses the square south to north.
# Schema: sfw_rl.worlds.ScenarioConfig, crowd: sfw_rl.worlds.CrowdConfig (docs/worlds.md).
#   python -m sfw_rl.evaluate scenario=square_crossing methods=[dwa,sfw,static_best] runs=10
source: crowd
world: crowd
num_scenarios: 50
seed: 0
crowd:
  pattern: square
  people: 5
  width: 10.0
  height: 10.0
  ped_speed: 0.6
  ped_radius: 0.3
  discomfort: 0.2
  time_limit: 60.0
  ped_jitter: 0.1
  speed_scale: [0.9, 1.1]
