# The paper's first world (training, and test episodes 1-6), rebuilt from the episodes' start poses and
# goals (shared/reference/sfw-reference.md section 3). Interior 11 x 19 m:
#   north corridor   y 7.0..9.5, the full width (2.5 m)           ep01 runs west along it
#   west corridor    x -0.5..2.5, y 1.0..7.0 (3.0 m)               ep02 runs south along it
#   two offices      N1 x 2.5..6.5 and N2 x 8.0..10.5, y 5.0..7.0, with 1.6 m doors
#   narrow passage   x 6.5..8.0 (1.5 m) joining the north and middle corridors
#   middle corridor  y 2.4..5.0, x 2.5..10.5 (2.6 m), a dead end in the east    ep03 starts here
#   south-west area  x -0.5..4.7, y -9.5..1.0/2.4 (with a shelf)    ep04 ends here, ep06 starts here
#   south-east hall  x 4.7..10.5, y -9.5..1.9 (open, two pillars)   ep05 crosses it
# The south-west area and the hall meet through a 1.6 m doorway (y -5.5..-3.9) and a 2 m gap at the top.
# Doors are 1.6 m: narrower ones stall slow walkers, whose goal force cannot beat the door jambs' repulsion.
name: paper_train
description: Training world of the paper (episodes 1-6); corridors, offices, a narrow passage and an open hall.
bounds: [-1.0, -10.0, 11.0, 10.0]
walls:
  - points: [[-0.5, -9.5], [10.5, -9.5], [10.5, 9.5], [-0.5, 9.5]]   # outer walls
    closed: true
  - points: [[2.5, 1.0], [2.5, 3.0]]                                # west corridor, east wall (south part)
  - points: [[2.5, 4.6], [2.5, 7.0], [3.8, 7.0]]                    # west corridor east wall, N1 north wall
  - points: [[5.4, 7.0], [6.5, 7.0], [6.5, 5.0], [4.5, 5.0]]        # N1 north wall (east), east and south walls
  - points: [[2.9, 5.0], [2.5, 5.0]]                                # N1 south wall (west of its door)
  - points: [[8.4, 5.0], [8.0, 5.0], [8.0, 7.0], [10.5, 7.0]]       # N2 south (west of door), west, north walls
  - points: [[10.0, 5.0], [10.5, 5.0]]                               # N2 south wall (east of its door)
  - points: [[10.5, 2.4], [5.2, 2.4], [5.2, 1.9], [10.5, 1.9]]      # 0.5 m thick wall under the middle corridor
  - points: [[4.7, -9.5], [4.7, -5.5]]                              # partition, south of the doorway
  - points: [[4.7, -3.9], [4.7, 0.0]]                               # partition, north of the doorway
obstacles:
  - box: {center: [0.6, -3.5], size: [1.0, 1.6]}                    # shelf in the south-west area
  - circle: {center: [6.2, -2.0], radius: 0.3}                      # hall pillars
  - circle: {center: [9.0, -5.0], radius: 0.3}
  - box: {center: [9.2, -8.3], size: [1.2, 1.2]}                    # cabinet in the hall's south-east corner
scenarios:
  # ---------------------------------------------------------------- test episodes 1-6 (the paper's poses)
  # Timing: the robot reaches arc length s of its global path at about 1 + s / 0.45 s; people's starts and
  # delays are set so that they reach the interaction point then.
  ep01:
    description: "Ep 1: head-on passing in the 2.5 m north corridor, two people walking east one after the other."
    robot: {start: [8.80, 8.32, -3.000], goal: [2.49, 8.11]}
    time_limit: 60
    pedestrians:
      - start: [1.0, 7.9]          # meets the robot near x = 5.8 at t ~ 8 s
        waypoints: [[10.0, 7.9]]
        cyclic: false
        speed: 0.6
      - start: [0.2, 8.7]          # meets it near x = 3.8 at t ~ 12 s
        waypoints: [[10.0, 8.7]]
        cyclic: false
        speed: 0.5
        delay: 4.9
    randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.1, goal_jitter: 0.15, ped_jitter: 0.2,
                    speed_scale: [0.8, 1.2], delay_jitter: 1.0}
  ep02:
    description: "Ep 2: overtaking a slow person walking south down the west corridor (pass on the left)."
    robot: {start: [1.50, 8.51, -1.571], goal: [0.76, 2.00]}
    time_limit: 60
    pedestrians:
      - start: [0.85, 7.6]         # the robot catches up near y = 6 at t ~ 7 s
        waypoints: [[0.85, 1.5], [1.6, -1.0]]
        cyclic: false
        speed: 0.25
    randomisation: {start_jitter: 0.1, start_yaw_jitter: 0.1, goal_jitter: 0.1, ped_jitter: 0.1,
                    speed_scale: [0.8, 1.2], delay_jitter: 0.5}
  ep03:
    description: "Ep 3: a person stands still on the path in the middle corridor; a second one comes through the gap."
    robot: {start: [8.77, 3.479, -3.139], goal: [8.70, 0.369]}
    time_limit: 90
    pedestrians:
      - start: [6.8, 3.5]          # on the global path, 2 m ahead of the robot (1.15 m left to its north)
        behaviour: static
      - start: [9.6, 0.9]          # walks west through the 2 m gap, head-on near (4.8, 1.1) at t ~ 16 s
        waypoints: [[5.0, 0.9], [3.3, -0.8], [1.5, -2.0]]
        cyclic: false
        speed: 0.5
        delay: 7.5
    randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.1, goal_jitter: 0.15, ped_jitter: 0.15,
                    speed_scale: [0.8, 1.2], delay_jitter: 1.0}
  ep04:
    description: "Ep 4: long route south; a pair walks north head-on, then a person crosses from the hall doorway."
    robot: {start: [3.90, 3.50, -1.576], goal: [1.15, -8.20]}
    time_limit: 90
    pedestrians:
      - start: [2.3, -7.8]         # pair walking north side by side, meets the robot near y = -2 at t ~ 14 s
        waypoints: [[2.7, -2.0], [3.6, 1.2], [3.6, 4.2]]
        cyclic: false
        speed: 0.5
        delay: 2.0
        group: 1
      - start: [3.0, -7.8]
        waypoints: [[3.4, -2.0], [4.2, 1.2], [4.2, 4.2]]
        cyclic: false
        speed: 0.5
        delay: 2.0
        group: 1
      - start: [8.0, -4.7]         # crosses west through the doorway, over the path near (2.9, -4.7) at t ~ 20 s
        waypoints: [[3.0, -4.7], [0.3, -5.8]]
        cyclic: false
        speed: 0.6
        delay: 11.2
    randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.1, goal_jitter: 0.15, ped_jitter: 0.2,
                    speed_scale: [0.8, 1.2], delay_jitter: 1.0}
  ep05:
    description: "Ep 5: open hall; a group of three walks north head-on, then a person crosses the path."
    robot: {start: [8.65, 1.00, -2.610], goal: [6.20, -8.02]}
    time_limit: 90
    pedestrians:
      - start: [6.4, -8.6]         # group of three abreast, meets the robot near (7.8, -3.2) at t ~ 11 s
        waypoints: [[7.0, -3.8], [7.2, 0.9]]
        cyclic: false
        speed: 0.5
        delay: 0.5
        group: 1
      - start: [7.1, -8.6]
        waypoints: [[7.7, -3.8], [7.9, 0.9]]
        cyclic: false
        speed: 0.5
        delay: 0.5
        group: 1
      - start: [7.8, -8.6]
        waypoints: [[8.4, -3.8], [8.6, 0.9]]
        cyclic: false
        speed: 0.5
        delay: 0.5
        group: 1
      - start: [10.0, -6.3]        # crosses west over the path near (6.8, -6.3) at t ~ 19 s
        waypoints: [[5.4, -6.3], [5.4, -8.7]]
        cyclic: false
        speed: 0.6
        delay: 13.5
    randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.1, goal_jitter: 0.15, ped_jitter: 0.2,
                    speed_scale: [0.8, 1.2], delay_jitter: 1.0}
  ep06:
    description: "Ep 6: through the 1.6 m doorway while a person comes through it the other way; a pair stands beyond it."
    robot: {start: [1.29, -8.00, 0.100], goal: [7.30, -7.15]}
    time_limit: 90
    pedestrians:
      - start: [8.5, -3.6]         # walks west through the doorway, meets the robot there at t ~ 12 s
        waypoints: [[5.6, -4.7], [3.8, -4.7], [0.9, -6.4]]
        cyclic: false
        speed: 0.55
        delay: 5.0
      - start: [5.4, -6.5]         # two people chatting 1 m beside the last stretch of the path
        behaviour: static
        group: 2
      - start: [5.4, -7.2]
        behaviour: static
        group: 2
      - start: [3.0, -7.0]         # walks ahead of the robot through the doorway, to the hall's far side
        waypoints: [[4.2, -4.9], [6.0, -4.4], [9.8, -3.0]]
        cyclic: false
        speed: 0.4
    randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.1, goal_jitter: 0.15, ped_jitter: 0.15,
                    speed_scale: [0.8, 1.2], delay_jitter: 1.0}
  # ---------------------------------------------------------------- hand-made training scenarios
  # (kept away from the test episodes' start/goal pairs, like the generated ones)
  narrow_passage:
    description: "Training: through the 1.5 m narrow passage while a person comes through it the other way."
    robot: {start: [5.5, 8.2, 0.0], goal: [9.3, 3.7]}
    time_limit: 60
    pedestrians:
      - start: [7.6, 3.8]          # meets the robot inside the passage at t ~ 9 s: one of them must wait
        waypoints: [[7.25, 4.3], [7.25, 7.8], [3.0, 8.6]]
        cyclic: false
        speed: 0.55
        delay: 1.0
    randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.2, goal_jitter: 0.15, ped_jitter: 0.2,
                    speed_scale: [0.8, 1.2], delay_jitter: 2.0}
  office_exit:
    description: "Training: out of office N1 into the north corridor, between people walking both ways."
    robot: {start: [4.6, 5.8, 1.571], goal: [8.9, 8.1]}
    time_limit: 60
    pedestrians:
      - start: [8.0, 8.0]          # walks west past the office door as the robot comes out
        waypoints: [[0.5, 8.0]]
        cyclic: false
        speed: 0.6
      - start: [0.5, 8.8]          # walks east along the corridor, level with the robot
        waypoints: [[10.0, 8.8]]
        cyclic: false
        speed: 0.5
        delay: 2.0
    randomisation: {start_jitter: 0.1, start_yaw_jitter: 0.2, goal_jitter: 0.15, ped_jitter: 0.2,
                    speed_scale: [0.8, 1.2], delay_jitter: 2.0}
  hall_crowd:
    description: "Training: diagonally across the open hall among four people walking back and forth and one standing."
    robot: {start: [4.0, 1.0, -0.3], goal: [9.6, -6.5]}
    time_limit: 80
    pedestrians:
      - start: [5.5, -1.0]         # back and forth; turning points 0.8 m from walls and pillars
        waypoints: [[9.7, -1.0], [5.5, -1.0]]
        speed: 0.5
      - start: [9.7, -3.0]
        waypoints: [[5.5, -3.0], [9.7, -3.0]]
        speed: 0.6
        delay: 2.0
      - start: [5.4, -5.0]
        waypoints: [[7.9, -5.0], [5.4, -5.0]]
        speed: 0.45
        delay: 4.0
      - start: [7.5, -8.7]
        waypoints: [[7.5, -0.5], [7.5, -8.7]]
        speed: 0.55
        delay: 1.0
      - start: [8.3, -4.0]
        behaviour: static
    randomisation: {start_jitter: 0.2, start_yaw_jitter: 0.3, goal_jitter: 0.2, ped_jitter: 0.3,
                    speed_scale: [0.8, 1.2], delay_jitter: 3.0}
  corridor_group:
    description: "Training: east along the middle corridor; a pair comes head-on while the robot overtakes a slow walker."
    robot: {start: [3.3, 3.7, 0.0], goal: [9.8, 3.7]}
    time_limit: 80
    pedestrians:
      - start: [10.0, 3.2]         # pair walking west side by side, meets the robot near x = 6 at t ~ 8 s
        waypoints: [[3.0, 3.2]]
        cyclic: false
        speed: 0.5
        group: 1
      - start: [10.0, 4.2]
        waypoints: [[3.0, 4.2]]
        cyclic: false
        speed: 0.5
        group: 1
      - start: [4.8, 3.5]          # slow walker, caught up near x = 7 at t ~ 10 s, turns into office N2
        waypoints: [[9.2, 3.5], [9.2, 6.0]]
        cyclic: false
        speed: 0.35
    randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.2, goal_jitter: 0.15, ped_jitter: 0.2,
                    speed_scale: [0.8, 1.2], delay_jitter: 1.5}
