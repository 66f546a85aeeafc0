# The small default world: a 12 x 8 m room with a 2.4 m wide corridor along its south side and a
# crossing corridor in the middle. Scenarios exercise crossing, passing (head-on) and overtaking.
name: default
description: Corridor with a junction; crossing, passing and overtaking cases.
bounds: [0.0, 0.0, 12.0, 8.0]
walls:
  - points: [[0, 0], [12, 0], [12, 8], [0, 8]]      # outer walls
    closed: true
  - points: [[0, 2.4], [5.0, 2.4], [5.0, 8]]        # corridor north side, west block
  - points: [[7.4, 8], [7.4, 2.4], [12, 2.4]]       # corridor north side, east block
obstacles:
  - circle: {center: [7.0, 5.5], radius: 0.25}        # a pillar beside the crossing corridor's walkway
scenarios:
  crossing:
    description: The robot drives east along the corridor; a person crosses it from the north corridor.
    robot: {start: [1.0, 1.2, 0.0], goal: [11.0, 1.2]}
    time_limit: 60
    pedestrians:
      - start: [6.2, 7.4]
        waypoints: [[6.2, 0.6], [6.2, 7.4]]
        speed: 0.6
    randomisation: {start_jitter: 0.15, goal_jitter: 0.15, ped_jitter: 0.1, speed_scale: [0.8, 1.2],
                    delay_jitter: 2.0}
  passing:
    description: Two people walk west along the corridor, head-on toward the robot driving east.
    robot: {start: [1.0, 1.2, 0.0], goal: [11.0, 1.2]}
    time_limit: 60
    pedestrians:
      - start: [11.0, 1.0]
        waypoints: [[1.0, 1.0]]
        cyclic: false
        speed: 0.6
      - start: [9.5, 1.6]
        waypoints: [[0.8, 1.6]]
        cyclic: false
        speed: 0.5
        delay: 2.0
    randomisation: {start_jitter: 0.15, goal_jitter: 0.15, ped_jitter: 0.1, speed_scale: [0.8, 1.2]}
  overtaking:
    description: A slow person walks east ahead of the robot in the corridor; a second one stands at the junction.
    robot: {start: [1.0, 1.2, 0.0], goal: [11.0, 1.2]}
    time_limit: 80
    pedestrians:
      - start: [2.6, 1.2]
        waypoints: [[9.4, 1.2]]   # stops 1.6 m short of the goal (not on it), ~20 s after the robot passed
        cyclic: false
        speed: 0.25
      - start: [6.2, 3.2]
        behaviour: static
    randomisation: {start_jitter: 0.1, goal_jitter: 0.1, ped_jitter: 0.1, speed_scale: [0.8, 1.2]}
  to_north:
    description: The robot turns from the corridor into the north corridor, past a person coming out of it.
    robot: {start: [1.0, 1.2, 0.0], goal: [6.2, 7.2]}
    time_limit: 60
    pedestrians:
      - start: [5.8, 7.2]
        waypoints: [[5.8, 1.2], [0.8, 1.2]]
        cyclic: false
        speed: 0.6
    randomisation: {start_jitter: 0.15, goal_jitter: 0.1, ped_jitter: 0.1, speed_scale: [0.8, 1.2]}
