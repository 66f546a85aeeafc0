# People as HuNavSim's pedestrians feel obstacles: one closest obstacle each, a wall or the robot
# (docs/planner.md, "Pedestrians and the robot"); everything else as sim/default.
defaults:
  - default
  - _self_

people: {obstacle_mode: nearest}
