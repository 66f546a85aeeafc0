scenario:
  source: generator
  world: rooms
  episodes: []
  num_scenarios: 128
  seed: 1
  include_world_scenarios: false
  generator:
    min_people: 0
    max_people: 8
    patterns:
      passing: 1.0
      overtaking: 1.0
      crossing: 1.0
      standing: 0.5
    group_probability: 0.25
    min_path_length: 4.0
    max_path_length: 12.0
    node_spacing: 0.5
    node_clearance: 0.6
    planner_resolution: 0.2
    start_yaw_offset: 0.5
    walk_speed:
    - 0.45
    - 0.75
    slow_speed:
    - 0.28
    - 0.36
    lateral_offset: 0.4
    standing_offset: 0.6
    overtake_gap:
    - 1.2
    - 3.0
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
    holdout: []
    holdout_tolerance: 1.0
    max_attempts: 200
    randomisation:
      start_jitter: 0.15
      start_yaw_jitter: 0.1
      goal_jitter: 0.15
      ped_jitter: 0.1
      speed_scale:
      - 0.9
      - 1.1
      delay_jitter: 1.0
  crowd:
    pattern: circle
    people: 5
    radius: 4.0
    width: 10.0
    height: 10.0
    noise: 0.5
    ped_speed: 0.6
    ped_radius: 0.3
    discomfort: 0.2
    time_limit: 60.0
    start_jitter: 0.0
    ped_jitter: 0.1
    speed_scale:
    - 0.9
    - 1.1
    delay_jitter: 0.0
    max_attempts: 1000
sim:
  device: ${device}
  dt: 0.1
  seed: ${seed}
  goal_tolerance: 0.3
  wall_margin: 0.0
  person_margin: 0.02
  map_resolution: 0.05
  robot:
    radius: 0.4
    v_max: 0.6
    w_max: 1.5
    acc_v: 1.0
    acc_w: 3.0
  lidar:
    beams: 360
    max_range: 3.0
    noise_std: 0.0
    sectors: 36
  people:
    robot_mode: obstacle
    robot_evasion: 0.0
    robot_clearance: 0.0
    social_weight: 2.1
    obstacle_mode: sum
    goal_radius: 0.3
    max_people: 0
  path:
    resolution: 0.1
    clearance_weight: 2.0
    clearance_scale: 3.0
planner:
  name: sfw
  device: ${device}
  dtype: float32
  rate_hz: 10.0
  v_max: 0.6
  v_min: 0.08
  w_max: 1.5
  min_rot_vel: 0.52
  max_trans_acc: 0.15
  max_rot_acc: 0.52
  n_v: 5
  n_w: 9
  sim_time: 2.5
  sim_granularity: 0.25
  prediction: exact
  predict_standing: true
  wp_tolerance: 2.0
  xy_goal_tolerance: 0.2
  approach_distance: 1.5
  robot_radius: 0.4
  people_radius: 0.35
  naive_goal_time: 1.0
  people_velocity: 0.5
  perception_range: 5.0
  laser_range: 3.0
  laser_stride: 5
  filter_people_points: true
  person_margin: 0.02
  wall_margin: 0.0
  safety_margin: 0.05
  costmap: laser
  costmap_size: 5.0
  costmap_resolution: 0.05
  obstacle_max_range: 2.5
  inflation_radius: 0.55
  cost_scaling: 3.0
  inscribed_radius: null
  recovery: true
  progress_distance: 0.5
  progress_time: 10.0
  recovery_wait: 5.0
  max_recoveries: 6
  give_way: true
  give_way_turn: 0.7
  give_way_turn_rate: 1.0
  give_way_speed: 0.15
  give_way_clearance: 0.1
  give_way_distance: 1.0
  obstacle_mode: mean
  sfm_goal_weight: 2.0
  sfm_obstacle_weight: 10.0
  sfm_people_weight: 2.1
  weights:
  - 1.0
  - 0.6
  - 0.8
  - 2.0
  - 2.0
  tie_eps: 1.0e-05
  compile: true
env:
  batch_size: 16
  agent_period: 0.5
  people_observed: 4
  people_range: 5.0
  goal_distance_scale: 20.0
  observe_motion: true
  stall_speed: 0.05
  stall_scale: 10.0
reward:
  c_d: 10.0
  c_h: 0.4
  c_v: 0.8
  c_o: 2.0
  c_p: 2.0
  c_s: 2.5
  collision: -400.0
  goal_bonus: 0.0
  timeout_penalty: 0.0
  local_goal_distance: 2.0
  proximity_cap: 2.5
  person_range: 5.0
  social_obstacle: false
  social_scale: 1.0
  social_cap: 1000000000.0
weights:
  low:
  - 0.1
  - 0.1
  - 0.1
  - 0.5
  - 0.5
  high:
  - 1.5
  - 1.0
  - 1.0
  - 3.0
  - 3.0
  initial:
  - 1.0
  - 0.6
  - 0.8
  - 2.0
  - 2.0
record:
  mcap: false
  rrd: false
  max_episodes: 12
name: layouts_rooms_gw
seed: 0
device: cpu
threads: 2
methods:
- dwa
- static_best
- stall_rule
- sfw_sac
checkpoint: null
checkpoints:
- models/sac_default_seeds/seed1.pt
- models/sac_default_seeds/seed3.pt
- models/sac_default_seeds/seed4.pt
- models/sac_default_seeds/seed0.pt
- models/sac_default_seeds/seed2.pt
runs: 1
static_best:
- 1.5
- 0.3
- 1.0
- 1.0
- 1.0
stall_rule:
  weights:
  - 1.5
  - 0.3
  - 1.0
  - 1.0
  - 1.0
  social: 0.5
  after: 1.5
  hold: 3.0
oracle_grid:
- - 1.0
  - 0.6
  - 0.8
  - 2.0
  - 0.0
- - 1.0
  - 0.6
  - 0.8
  - 2.0
  - 0.5
- - 1.0
  - 0.6
  - 0.8
  - 2.0
  - 1.0
- - 1.0
  - 0.6
  - 0.8
  - 2.0
  - 2.0
- - 1.5
  - 0.3
  - 1.0
  - 1.0
  - 0.0
- - 1.5
  - 0.3
  - 1.0
  - 1.0
  - 0.5
- - 1.5
  - 0.3
  - 1.0
  - 1.0
  - 1.0
- - 1.5
  - 0.3
  - 1.0
  - 1.0
  - 2.0
n_boot: 1000
compare_to: static_best
plots: false
suite_name: custom
plot_episodes: []
sources:
- outputs/r39/layouts5_rooms_gw
