# Simulator (sfw_rl/sim/config.py:SimConfig). dt is the physics step; the planner runs at planner.rate_hz.
device: ${device}
dt: 0.1
seed: ${seed}
goal_tolerance: 0.3
robot: {radius: 0.4, v_max: 0.6, w_max: 1.5, acc_v: 1.0, acc_w: 3.0}
lidar: {beams: 360, max_range: 3.0, noise_std: 0.0, sectors: 36}
people: {robot_mode: obstacle, social_weight: 2.1, obstacle_mode: sum}
