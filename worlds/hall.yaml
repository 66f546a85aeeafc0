name: hall
description: A 24 x 16 m hall centred on the origin, split by a partition with two doors, pillars and a crate.
bounds: [-12.0, -8.0, 12.0, 8.0]
walls:
  - points: [[-12, -8], [12, -8], [12, 8], [-12, 8]]
    closed: true
  - points: [[0, -8], [0, -1.0]]
  - points: [[0, 1.0], [0, 3.0]]
  - points: [[0, 4.6], [0, 8]]
obstacles:
  - circle: {center: [-6, -4], radius: 0.3}
  - circle: {center: [-6, 4], radius: 0.3}
  - circle: {center: [6, -4], radius: 0.3}
  - circle: {center: [6, 4], radius: 0.3}
  - circle: {center: [-3, 0], radius: 0.4}
  - box: {center: [7.5, 0.5], size: [2.0, 1.0], yaw: 0.3}
scenarios:
  across:
    description: Across the hall through the wide door, a person walking the other way.
    robot: {start: [-10, -6, 0.0], goal: [10, 6]}
    time_limit: 90
    pedestrians:
      - start: [9, -2]
        waypoints: [[2, -0.2], [-2, -0.2], [-3, -1.4], [-9, -5]]
        cyclic: false
        speed: 0.6
