name: lcorridor
description: An L-shaped 2.2 m corridor with an alcove, far from the origin (x 100-120, y 200-215).
bounds: [100.0, 200.0, 120.0, 215.0]
walls:
  - points: [[100, 200], [120, 200], [120, 215], [100, 215]]
    closed: true
obstacles:
  - box: {center: [103.0, 208.6], size: [6.0, 12.8], yaw: 0.0}
  - box: {center: [109.0, 210.5], size: [6.0, 9.0], yaw: 0.0}
  - box: {center: [114.9, 208.6], size: [5.8, 12.8], yaw: 0.0}
scenarios:
  around_the_corner:
    description: West end of the corridor to the top of the north leg, a person coming down it.
    robot: {start: [101.2, 201.1, 0.0], goal: [118.9, 213.5]}
    time_limit: 90
    pedestrians:
      - start: [118.9, 213.0]
        waypoints: [[118.9, 201.1], [101.5, 201.1]]
        cyclic: false
        speed: 0.6
