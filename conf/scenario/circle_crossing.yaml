# The crowd-navigation field's circle-crossing benchmark (CrowdNav): people start on a circle and walk to
# the antipodal point, the robot crosses the circle. Schema: sfw_rl.worlds.ScenarioConfig, crowd:
# sfw_rl.worlds.CrowdConfig (docs/worlds.md).
#   python -m sfw_rl.evaluate scenario=circle_crossing methods=[dwa,sfw,static_best] runs=10
#   python -m sfw_rl.evaluate scenario=circle_crossing scenario.crowd.people=10 scenario.crowd.radius=5
source: crowd
world: crowd
num_scenarios: 50
seed: 0
crowd:
  pattern: circle
  people: 5
  radius: 4.0
  noise: 0.5
  ped_speed: 0.6
  ped_radius: 0.3
  discomfort: 0.2
  time_limit: 60.0
  ped_jitter: 0.1
  speed_scale: [0.9, 1.1]
