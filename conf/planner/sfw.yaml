# SFW planner (sfw_rl/planner/config.py:PlannerConfig; docs/planner.md). Paper Table "Controller
# parameters" and, where the paper is silent, the published planner's config (docs/model.md section 2).
name: sfw
device: ${device}
dtype: float32
rate_hz: 10.0
# kinematics and rollout
v_max: 0.6
v_min: 0.08
w_max: 1.5
min_rot_vel: 0.52
max_trans_acc: 0.15
max_rot_acc: 0.52
n_v: 5                # candidate grid 5 x 9 minus (0, 0) = 44 candidates
n_w: 9
sim_time: 2.5
sim_granularity: 0.25
prediction: exact     # exact: people predicted per candidate (reference) | cheap: once per row, shared
predict_standing: true   # standing / still-waiting people stay in place in the prediction
# path and goal
wp_tolerance: 2.0
xy_goal_tolerance: 0.2
approach_distance: 1.5
# robot, people, perception
robot_radius: 0.4
people_radius: 0.35
naive_goal_time: 1.0
people_velocity: 0.5
perception_range: 5.0
laser_range: 3.0
laser_stride: 5       # every k-th beam as an SFM obstacle point (1 = all 360; 5: 72, same decision on 99%)
filter_people_points: true
# collision geometry shared with the simulator (sfw_rl/sim/collision.py): the env copies the sim's margins
person_margin: 0.02
wall_margin: 0.0
safety_margin: 0.05   # extra gap on top of the simulator's margins
# Nav2-style local costmap: laser (obstacle layer from the scan + inflation, 5 x 5 m rolling window; the
# paper's nav2 config) | static (inflated world map) | both
costmap: laser
costmap_size: 5.0
costmap_resolution: 0.05
obstacle_max_range: 2.5
inflation_radius: 0.55
cost_scaling: 3.0
inscribed_radius: null   # null = robot_radius
# nav2 progress checker (0.5 m within 10 s) and recovery (stop, wait 5 s, clear costmaps, retry; 6 times)
recovery: true
progress_distance: 0.5
progress_time: 10.0
recovery_wait: 5.0
max_recoveries: 6
# SFM of the social work and the prediction (lightsfm defaults; applied, unlike the reference)
obstacle_mode: mean
sfm_goal_weight: 2.0
sfm_obstacle_weight: 10.0
sfm_people_weight: 2.1
# cost weights [distance, heading, velocity, costmap, social]
weights: [1.0, 0.6, 0.8, 2.0, 2.0]
tie_eps: 1.0e-05
compile: false
