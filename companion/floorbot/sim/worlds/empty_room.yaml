# An empty 4 m x 3 m room: the inner wall faces are at x = 0, x = 4, y = 0, y = 3.
format: floorbot-world/1
name: empty_room
description: An empty 4 m x 3 m room with a plain floor.
start: [2.0, 1.5, 0.0]
floor:
  material: plain
  colour: [196, 190, 180]
walls:
  - name: walls
    points: [[-0.05, -0.05], [4.05, -0.05], [4.05, 3.05], [-0.05, 3.05]]
    closed: true
    thickness_m: 0.1
