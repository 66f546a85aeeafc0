# Training scenarios (the default for training): generated in the paper's first world, plus its hand-made
# training scenarios; the test episodes ep01-ep06 of that world are held out. Schema:
# sfw_rl.worlds.ScenarioConfig, keys documented in docs/worlds.md.
source: generator
world: paper_train
num_scenarios: 1000
seed: 0
include_world_scenarios: true
generator:
  min_people: 0
  max_people: 8
  patterns: {passing: 1.0, overtaking: 1.0, crossing: 1.0, standing: 0.5}
  group_probability: 0.25
  min_path_length: 4.0
  max_path_length: 12.0
  node_spacing: 0.5
  node_clearance: 0.6
  planner_resolution: 0.2
  start_yaw_offset: 0.5
  walk_speed: [0.45, 0.75]
  slow_speed: [0.28, 0.36]
  lateral_offset: 0.4
  standing_offset: 0.6
  overtake_gap: [1.2, 3.0]
  crossing_min_extent: 1.0
  crossing_max_extent: 4.0
  pass_gap: 1.0
  robot_speed: 0.45
  robot_start_delay: 1.0
  ped_radius: 0.35
  ped_clearance: 0.35
  turn_clearance: 0.75
  time_limit_base: 20.0
  time_limit_speed: 0.25
  time_limit_max: 90.0
  holdout: [ep01, ep02, ep03, ep04, ep05, ep06]
  holdout_tolerance: 1.0
  max_attempts: 200
  randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.1, goal_jitter: 0.15, ped_jitter: 0.1,
                  speed_scale: [0.9, 1.1], delay_jitter: 1.0}
