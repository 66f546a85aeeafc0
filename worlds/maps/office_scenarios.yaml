# Hand-placed scenarios of the imported office map (worlds/office.yaml is generated from this file with
#   python -m sfw_rl.worlds import-map worlds/maps/office.yaml --scenarios worlds/maps/office_scenarios.yaml --out worlds/office.yaml
# ). Free space: room A x 0-5.9, y 0-3.45 (door x 1.8-3.4); room B x 6.05-12 (door x 8.2-9.8); the corridor
# y 3.6-6.0 along the whole floor; the lab y 6.15-9 north of it (open to the corridor from x 4 to 9.5), with
# a desk (x 5-7, y 7.4-8.2), a pillar at (8.5, 7.6) and the store room (x >= 10, y >= 7) closed off.
# People are timed for a robot reaching arc length s of its path at about 1 + s / 0.45 seconds.
corridor_passing:
  description: Two people walk west down the 2.4 m corridor, head-on toward the robot driving east.
  robot: {start: [0.8, 4.8, 0.0], goal: [11.2, 4.8]}
  time_limit: 60
  pedestrians:
    - {start: [11.2, 5.2], waypoints: [[0.8, 5.2]], cyclic: false, speed: 0.6}   # meets the robot near x 6 at ~12 s
    - {start: [11.2, 4.4], waypoints: [[0.8, 4.4]], cyclic: false, speed: 0.5, delay: 6.0}
  randomisation: {start_jitter: 0.1, start_yaw_jitter: 0.1, goal_jitter: 0.1, ped_jitter: 0.1,
                  speed_scale: [0.9, 1.1], delay_jitter: 1.0}
room_exit:
  description: Out of room A through its 1.6 m door, across the corridor while someone walks past, into the lab.
  robot: {start: [3.0, 1.6, 1.571], goal: [3.0, 7.7]}
  time_limit: 60
  pedestrians:
    - {start: [0.8, 4.6], waypoints: [[11.2, 4.6]], cyclic: false, speed: 0.6, delay: 3.0}  # at the door at ~6 s
    - {start: [9.0, 4.4], waypoints: [[1.0, 4.4]], cyclic: false, speed: 0.6, delay: 0.0}   # from the east, ~10 s
  randomisation: {start_jitter: 0.1, start_yaw_jitter: 0.1, goal_jitter: 0.1, ped_jitter: 0.1,
                  speed_scale: [0.9, 1.1], delay_jitter: 1.0}
lab_crowd:
  description: From the corridor into the lab past a person pacing in front of the desk, one walking down the corridor and a chatting pair.
  robot: {start: [4.6, 4.6, 0.785], goal: [9.2, 8.3]}
  time_limit: 60
  pedestrians:
    - {start: [9.0, 6.7], waypoints: [[4.6, 6.7], [9.0, 6.7]], cyclic: true, speed: 0.5}
    - {start: [11.2, 4.4], waypoints: [[0.8, 4.4]], cyclic: false, speed: 0.6, delay: 2.0}
    - {start: [7.4, 5.2], waypoints: [], behaviour: static, group: 1}
    - {start: [7.4, 4.5], waypoints: [], behaviour: static, group: 1}
  randomisation: {start_jitter: 0.1, start_yaw_jitter: 0.1, goal_jitter: 0.1, ped_jitter: 0.1,
                  speed_scale: [0.9, 1.1], delay_jitter: 1.0}
room_to_room:
  description: From room B to room A by the corridor, overtaking a slow walker, while someone comes out of room A's door.
  robot: {start: [10.5, 1.5, 1.571], goal: [3.8, 1.6]}
  time_limit: 90
  pedestrians:
    - {start: [8.0, 4.7], waypoints: [[0.8, 4.7]], cyclic: false, speed: 0.3, delay: 2.0}
    - {start: [2.6, 1.8], waypoints: [[2.6, 4.6], [4.6, 5.2], [4.6, 6.8]], cyclic: false, speed: 0.5, delay: 20.0}
  randomisation: {start_jitter: 0.1, start_yaw_jitter: 0.1, goal_jitter: 0.1, ped_jitter: 0.1,
                  speed_scale: [0.9, 1.1], delay_jitter: 1.0}
