name: quadrotor_0-window
environment:
  min: [1, 0.5, 1]
  max: [5, 5.5, 3]
  obstacles:
    - type: box
      center: [4, 3, 2]
      size: [2, .3, 2]
    - type: box
      center: [1.1, 3, 1.9]
      size: [.2, .3, 1]
    # horizontal
    - type: box
      center: [2, 3, 2.7]
      size: [2, .3, .6]
    # horizontal
    - type: box
      center: [2, 3, 1.2]
      size: [2, .3, .4]
robots:
  - type: quad3d_v0
    start: [4., 1., 2., 0, 0, 0, 1, 0, 0, 0, 0, 0, 0]
    goal: [4., 5., 2., 0, 0, 0, 1, 0, 0, 0, 0, 0, 0]
