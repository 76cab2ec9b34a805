# A narrow L-shaped corridor, 0.6 m wide: one leg along x (x 0..4, y 0..0.6), one along y
# (x 3.4..4, y 0..3). Inner wall faces lie on those numbers; the walls are 0.1 m thick.
format: floorbot-world/1
name: corridor
description: A narrow L-shaped corridor, 0.6 m wide, legs of 4 m and 3 m.
start: [0.3, 0.3, 0.0]
floor:
  material: tiles
  colour: [205, 200, 190]
walls:
  - name: corridor walls
    points:
      - [-0.05, -0.05]
      - [4.05, -0.05]
      - [4.05, 3.05]
      - [3.35, 3.05]
      - [3.35, 0.65]
      - [-0.05, 0.65]
    closed: true
    thickness_m: 0.1
