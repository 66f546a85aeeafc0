# An open 15 x 15 m floor for the crowd-navigation benchmark settings (circle and square crossing,
# conf/scenario/circle_crossing.yaml, square_crossing.yaml; sfw_rl/worlds/crowd.py draws their scenarios).
# Only a boundary wall far from the action: the crowd is the obstacle.
name: crowd
description: Open floor for the circle-crossing and square-crossing crowd benchmarks (no obstacles).
bounds: [-8.0, -8.0, 8.0, 8.0]
walls:
  - points: [[-7.5, -7.5], [7.5, -7.5], [7.5, 7.5], [-7.5, 7.5]]
    closed: true
scenarios:
  circle_example:
    description: Circle crossing by hand, five people on a 4 m circle walking to the antipodal points.
    robot: {start: [0.0, -4.0, 1.571], goal: [0.0, 4.0]}
    time_limit: 60
    pedestrians:
      - {start: [4.0, 0.0], waypoints: [[-4.0, 0.0]], cyclic: false, speed: 0.6, radius: 0.3}
      - {start: [1.236, 3.804], waypoints: [[-1.236, -3.804]], cyclic: false, speed: 0.6, radius: 0.3}
      - {start: [-3.236, 2.351], waypoints: [[3.236, -2.351]], cyclic: false, speed: 0.6, radius: 0.3}
      - {start: [-3.236, -2.351], waypoints: [[3.236, 2.351]], cyclic: false, speed: 0.6, radius: 0.3}
      - {start: [1.236, -3.804], waypoints: [[-1.236, 3.804]], cyclic: false, speed: 0.6, radius: 0.3}
    randomisation: {ped_jitter: 0.1, speed_scale: [0.9, 1.1]}
