# Simulator (sfw_rl/sim/config.py:SimConfig). dt is the physics step; the planner runs at planner.rate_hz.
device: ${device}
dt: 0.1
seed: ${seed}
goal_tolerance: 0.3
robot: {radius: 0.4, v_max: 0.6, w_max: 1.5, acc_v: 1.0, acc_w: 3.0}
lidar: {beams: 360, max_range: 3.0, noise_std: 0.0, sectors: 36}
# how pedestrians treat the robot: obstacle (the paper's), agent, both or ignore; robot_evasion (a sideways
# part of the robot's repulsion) and robot_clearance (extra gap kept to it) are experiment knobs, off
# (docs/planner.md, "Pedestrians and the robot")
people: {robot_mode: obstacle, robot_evasion: 0.0, robot_clearance: 0.0, social_weight: 2.1, obstacle_mode: sum}
# collision geometry (sfw_rl/sim/collision.py), shared with the planner (which adds planner.safety_margin)
person_margin: 0.02
wall_margin: 0.0
