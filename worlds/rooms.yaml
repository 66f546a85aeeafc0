name: rooms
description: Four 8 x 6 m rooms joined by 1.6 m doors.
bounds: [0.0, 0.0, 16.0, 12.0]
walls:
  - points: [[0, 0], [16, 0], [16, 12], [0, 12]]
    closed: true
  - points: [[8, 0], [8, 2]]
  - points: [[8, 3.6], [8, 8.4]]
  - points: [[8, 10], [8, 12]]
  - points: [[0, 6], [3.2, 6]]
  - points: [[4.8, 6], [11.2, 6]]
  - points: [[12.8, 6], [16, 6]]
obstacles:
  - box: {center: [4.0, 3.0], size: [1.6, 0.8], yaw: 0.0}
  - circle: {center: [12.0, 9.0], radius: 0.5}
scenarios:
  diagonal:
    description: From the south-west room to the north-east room, a person walking west through the north rooms.
    robot: {start: [1.5, 1.5, 0.0], goal: [14.5, 7.5]}
    time_limit: 120
    pedestrians:
      - start: [14.5, 10.8]
        waypoints: [[9.5, 9.2], [6.5, 9.2], [2.0, 10.0]]
        cyclic: false
        speed: 0.6
