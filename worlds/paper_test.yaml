# The paper's second, unseen world (test episodes 7-12), rebuilt from the episodes' start poses and goals
# (shared/reference/sfw-reference.md section 3). Interior 13.8 x 12 m:
#   north corridor    y 3.1..5.5 (2.4 m), from the west wall to the curved passage   ep08 runs east along it
#   spine             x -1.0..1.8 (2.8 m), y -4.0..3.1, north-south                   ep07, ep09 use it
#   west hall         x -6.5..-1.0, y -4.0..3.1 (open, one pillar); 1.6 m doors to the north corridor,
#                     a 2 m opening to the spine and a 2 m doorway to the south corridor    ep11 crosses it
#   south corridor    y -6.5..-4.0 (2.5 m), the full width
#   curved passage    1.8 m wide U-turn (centre line radius 2.5 m around (3.5, 1.5)) from the north corridor
#                     to the lab; built from 15-degree wall segments                  ep10 drives through it
#   lab               x 1.8..7.3, y -4.0..-1.9, reached by the passage or a 1.6 m door from the south corridor
name: paper_test
description: Unseen test world of the paper (episodes 7-12); corridors, a junction, an open hall and a curved passage.
bounds: [-7.0, -7.0, 8.0, 6.0]
walls:
  - points: [[-6.5, -6.5], [7.3, -6.5], [7.3, 5.5], [-6.5, 5.5]]     # outer walls
    closed: true
  - points: [[-6.5, 3.1], [-5.35, 3.1]]                              # north corridor south wall / west hall
  - points: [[-3.75, 3.1], [-3.0, 3.1]]
  - points: [[-1.4, 3.1], [-1.0, 3.1], [-1.0, 0.5]]                # ... and the spine's west wall
  - points: [[-1.0, -1.5], [-1.0, -4.0], [-2.5, -4.0]]              # spine west wall, west hall south wall
  - points: [[-4.5, -4.0], [-6.5, -4.0]]
  - points: [[1.8, -0.1], [3.5, -0.1], [3.914, -0.045], [4.3, 0.114], [4.631, 0.369], [4.886, 0.7],
             [5.045, 1.086], [5.1, 1.5], [5.045, 1.914], [4.886, 2.3], [4.631, 2.631], [4.3, 2.886],
             [3.914, 3.045], [3.5, 3.1], [1.8, 3.1]]               # core: the passage's inner wall
    closed: true
  - points: [[2.3, 5.5], [2.9, 4.9], [3.5, 4.9], [4.38, 4.784], [5.2, 4.444], [5.904, 3.904], [6.444, 3.2],
             [6.784, 2.38], [6.9, 1.5], [6.784, 0.62], [6.444, -0.2], [5.904, -0.904], [5.2, -1.444],
             [4.38, -1.784], [3.5, -1.9], [7.3, -1.9]]             # the passage's outer wall, lab north wall
  - points: [[1.8, -0.1], [1.8, -4.0], [5.3, -4.0]]                 # spine east wall, lab south wall
  - points: [[6.9, -4.0], [7.3, -4.0]]
obstacles:
  - circle: {center: [-4.9, -0.3], radius: 0.3}                     # west hall pillar
scenarios:
  # ---------------------------------------------------------------- test episodes 7-12
  # Timing: the robot reaches arc length s of its global path at about 1 + s / 0.45 s; people's starts and
  # delays are set so that they reach the interaction point then.
  ep07:
    description: "Ep 7: north up the spine; a person crosses out of the west hall at the junction, then a pair comes head-on."
    robot: {start: [-0.30, -4.50, 1.570], goal: [0.60, 2.00]}
    time_limit: 60
    pedestrians:
      - start: [-4.3, -0.4]        # crosses the path near (0.4, -0.5) at t ~ 10.5 s, then turns south
        waypoints: [[1.1, -0.6], [1.1, -5.2], [5.5, -5.2]]
        cyclic: false
        speed: 0.6
        delay: 2.8
      - start: [-0.4, 4.4]         # pair walking south on the spine's west half, meets the robot near y = 0
        waypoints: [[-0.4, -4.6], [-5.5, -4.6]]
        cyclic: false
        speed: 0.5
        delay: 3.7
        group: 1
      - start: [0.3, 4.4]
        waypoints: [[0.3, -5.3], [-5.5, -5.3]]
        cyclic: false
        speed: 0.5
        delay: 3.7
        group: 1
    randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.1, goal_jitter: 0.15, ped_jitter: 0.2,
                    speed_scale: [0.8, 1.2], delay_jitter: 1.0}
  ep08:
    description: "Ep 8: east along the north corridor; a person steps out of a hall door across the path, another comes head-on."
    robot: {start: [-5.00, 4.25, 0.000], goal: [0.60, 4.20]}
    time_limit: 60
    pedestrians:
      - start: [-2.2, 1.0]         # through the door at x = -2.2, over the path at t ~ 7 s, then west
        waypoints: [[-2.2, 3.1], [-2.2, 4.8], [-6.0, 4.8]]
        cyclic: false
        speed: 0.5
      - start: [1.2, 3.8]          # walks west along the corridor, head-on near x = -0.9 at t ~ 10 s
        waypoints: [[-6.0, 3.8]]
        cyclic: false
        speed: 0.6
        delay: 6.4
    randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.1, goal_jitter: 0.15, ped_jitter: 0.2,
                    speed_scale: [0.8, 1.2], delay_jitter: 1.0}
  ep09:
    description: "Ep 9: south down the spine, overtaking a slow walker while another person comes up head-on."
    robot: {start: [0.60, 4.25, -1.570], goal: [0.60, -4.50]}
    time_limit: 60
    pedestrians:
      - start: [0.3, 2.4]          # slow walker, caught up near y = -0.5 at t ~ 11 s
        waypoints: [[0.3, -3.6], [-0.3, -5.2], [-5.5, -5.2]]
        cyclic: false
        speed: 0.25
      - start: [4.5, -5.2]         # from the south corridor up the spine, meets the robot near y = -1.8
        waypoints: [[1.1, -5.0], [1.1, 2.5], [1.3, 4.3], [-5.0, 4.3]]
        cyclic: false
        speed: 0.6
        delay: 3.3
    randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.1, goal_jitter: 0.15, ped_jitter: 0.2,
                    speed_scale: [0.8, 1.2], delay_jitter: 1.0}
  ep10:
    description: "Ep 10: the narrow (1.8 m) curved passage, two people coming out of the lab through it."
    robot: {start: [2.50, 4.00, 0.000], goal: [2.50, -1.00]}
    time_limit: 90
    pedestrians:
      - start: [2.4, -2.9]         # meets the robot at the passage's apex (6.0, 1.5) at t ~ 12 s
        waypoints: [[2.4, -1.0], [3.5, -1.0], [4.75, -0.665], [5.665, 0.25], [6.0, 1.5], [5.665, 2.75],
                    [4.75, 3.665], [3.5, 4.0], [1.0, 4.3], [-5.0, 4.3]]
        cyclic: false
        speed: 0.6
        delay: 0.3
      - start: [3.2, -3.0]         # four seconds behind, meets the robot in the passage's second half
        waypoints: [[2.4, -1.0], [3.5, -1.0], [4.75, -0.665], [5.665, 0.25], [6.0, 1.5], [5.665, 2.75],
                    [4.75, 3.665], [3.5, 4.0], [1.0, 3.8], [-5.0, 3.8]]
        cyclic: false
        speed: 0.55
        delay: 4.3
    randomisation: {start_jitter: 0.1, start_yaw_jitter: 0.1, goal_jitter: 0.1, ped_jitter: 0.1,
                    speed_scale: [0.8, 1.2], delay_jitter: 1.0}
  ep11:
    description: "Ep 11: across the open west hall through a dense crowd of seven people crossing it back and forth."
    robot: {start: [-3.50, -5.25, 1.571], goal: [-3.50, 2.00]}
    time_limit: 90
    pedestrians:
      # lanes across the hall, each timed to meet the robot where it crosses them; turning points keep
      # 0.8 m from walls and the pillar, where a walker's goal force still beats the walls' repulsion
      - start: [-5.7, -2.6]
        waypoints: [[-1.8, -2.6], [-5.7, -2.6]]
        speed: 0.5
        delay: 2.8
      - start: [-1.8, -1.2]        # a pair walking west
        waypoints: [[-5.7, -1.2], [-1.8, -1.2]]
        speed: 0.5
        delay: 5.8
        group: 1
      - start: [-1.8, -1.9]
        waypoints: [[-5.7, -1.9], [-1.8, -1.9]]
        speed: 0.5
        delay: 5.8
        group: 1
      - start: [1.0, -0.5]         # between the spine and the hall, through the 2 m opening
        waypoints: [[-3.8, -0.4], [1.0, -0.5]]
        speed: 0.6
        delay: 4.8
      - start: [-5.7, 0.4]
        waypoints: [[-1.8, 0.4], [-5.7, 0.4]]
        speed: 0.5
        delay: 9.5
      - start: [-1.8, 1.2]
        waypoints: [[-5.7, 1.2], [-1.8, 1.2]]
        speed: 0.55
        delay: 12.9
      - start: [-5.7, 2.3]         # diagonally across the hall
        waypoints: [[-1.8, -3.2], [-5.7, 2.3]]
        speed: 0.5
        delay: 4.3
    randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.1, goal_jitter: 0.15, ped_jitter: 0.2,
                    speed_scale: [0.8, 1.2], delay_jitter: 1.0}
  ep12:
    description: "Ep 12: mixed; overtake a slow walker, pass a chatting pair and an oncoming person, a person crosses at the goal."
    robot: {start: [5.00, -5.25, 3.142], goal: [0.40, -1.00]}
    time_limit: 90
    pedestrians:
      - start: [3.7, -5.6]         # slow walker in the south corridor, caught up near x = 2.3 at t ~ 7 s
        waypoints: [[-6.0, -5.6]]
        cyclic: false
        speed: 0.25
      - start: [-0.45, -2.9]       # two people chatting on the spine's west side
        behaviour: static
        group: 1
      - start: [-0.45, -2.2]
        behaviour: static
        group: 1
      - start: [1.0, 3.6]          # down the spine, head-on near y = -2.5 at t ~ 15.5 s
        waypoints: [[1.0, -5.0], [5.5, -5.0]]
        cyclic: false
        speed: 0.6
        delay: 5.3
      - start: [-4.0, -0.7]        # out of the west hall, over the path next to the goal at t ~ 19 s
        waypoints: [[1.1, -0.7], [1.1, 3.6], [-5.5, 4.0]]
        cyclic: false
        speed: 0.5
        delay: 10.0
    randomisation: {start_jitter: 0.15, start_yaw_jitter: 0.1, goal_jitter: 0.15, ped_jitter: 0.15,
                    speed_scale: [0.8, 1.2], delay_jitter: 1.0}
