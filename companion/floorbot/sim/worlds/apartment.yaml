# The default world: a furnished apartment of 7.5 m x 5.5 m (41 m^2).
# Inner faces of the outer walls are at x = 0, x = 7.5, y = 0, y = 5.5.
#   bedroom  x 0 .. 3.2,   y 0 .. 3     (bed, wardrobe, nightstand)
#   hallway  x 3.2 .. 4.4, y 0 .. 3     (closed front door, shoe cabinet, coat stand)
#   kitchen  x 4.4 .. 7.5, y 0 .. 3     (counters, fridge, a stool)
#   living   x 0 .. 4.4,   y 3 .. 5.5   (sofa, coffee table on a rug, TV stand, armchair, lamp)
#   dining   x 4.4 .. 7.5, y 3 .. 5.5   (table with six chairs on thin legs, a plant)
format: floorbot-world/1
name: apartment
description: >-
  A furnished 41 m^2 apartment: living room, dining area, kitchen, bedroom and hallway,
  with doors between the rooms, a rug, wood and tile floors.
start: [3.0, 3.6, 0.0]

floor:
  material: wood
  colour: [176, 132, 88]
  regions:
    - {name: kitchen tiles, centre: [5.95, 1.5], size: [3.1, 3.0], material: tiles, colour: [222, 222, 214]}
    - {name: hallway tiles, centre: [3.8, 1.5], size: [1.2, 3.0], material: tiles, colour: [190, 186, 176]}
    - {name: living rug, centre: [1.7, 4.15], size: [2.4, 1.6], material: rug, colour: [150, 45, 50]}

walls:
  - name: outer
    points: [[-0.05, -0.05], [7.55, -0.05], [7.55, 5.55], [-0.05, 5.55]]
    closed: true
    thickness_m: 0.1
  - name: living wall
    points: [[0.0, 3.0], [7.5, 3.0]]
    thickness_m: 0.08
  - name: bedroom wall
    points: [[3.2, 0.0], [3.2, 3.0]]
    thickness_m: 0.08
  - name: kitchen wall
    points: [[4.4, 0.0], [4.4, 3.0]]
    thickness_m: 0.08

doors:
  - {name: front door, wall: outer, at_m: 3.85, width_m: 0.9, state: closed}
  - {name: bedroom door, wall: bedroom wall, at_m: 2.2, width_m: 0.8, state: open}
  - {name: kitchen door, wall: kitchen wall, at_m: 1.6, width_m: 0.8, state: open}
  - {name: hall opening, wall: living wall, at_m: 3.8, width_m: 0.9, state: open}
  - {name: kitchen opening, wall: living wall, at_m: 6.0, width_m: 1.4, state: open}

furniture:
  # living room
  - {type: box, name: sofa, centre: [1.7, 5.05], size: [2.0, 0.85], z_min_m: 0.08, height_m: 0.75,
     colour: [70, 90, 120]}
  - {type: table, name: coffee table, centre: [1.7, 4.05], size: [1.0, 0.55], height_m: 0.45}
  - {type: box, name: tv stand, centre: [1.7, 3.25], size: [1.4, 0.4], height_m: 0.5,
     colour: [60, 60, 60]}
  - {type: box, name: armchair, centre: [3.5, 4.5], size: [0.8, 0.8], yaw_deg: -20, z_min_m: 0.05,
     height_m: 0.8, colour: [90, 110, 80]}
  - {type: cylinder, name: lamp base, group: floor lamp, centre: [0.3, 4.3], radius_m: 0.15,
     height_m: 0.03, colour: [40, 40, 40]}
  - {type: cylinder, name: lamp pole, group: floor lamp, centre: [0.3, 4.3], radius_m: 0.015,
     z_min_m: 0.03, height_m: 1.5, colour: [40, 40, 40]}
  # dining area
  - {type: table, name: dining table, centre: [6.0, 4.3], size: [1.4, 0.8], height_m: 0.73}
  - {type: chair, name: chair south west, centre: [5.65, 3.65], yaw_deg: 90}
  - {type: chair, name: chair south east, centre: [6.35, 3.65], yaw_deg: 90}
  - {type: chair, name: chair north west, centre: [5.65, 4.95], yaw_deg: -90}
  - {type: chair, name: chair north east, centre: [6.35, 4.95], yaw_deg: -90}
  - {type: chair, name: chair west, centre: [5.05, 4.3], yaw_deg: 0}
  - {type: chair, name: chair east, centre: [6.95, 4.3], yaw_deg: 180}
  - {type: cylinder, name: plant, centre: [7.15, 5.15], radius_m: 0.2, height_m: 0.6,
     colour: [60, 120, 60]}
  # kitchen
  - {type: box, name: fridge, centre: [4.83, 0.33], size: [0.7, 0.65], height_m: 1.8,
     colour: [230, 230, 235]}
  - {type: box, name: counter, centre: [6.35, 0.3], size: [2.3, 0.6], height_m: 0.9,
     colour: [200, 200, 205]}
  - {type: box, name: counter side, centre: [7.2, 1.35], size: [0.6, 1.5], height_m: 0.9,
     colour: [200, 200, 205]}
  - {type: chair, name: kitchen stool, centre: [5.6, 2.2], size: [0.35, 0.35], seat_height_m: 0.65,
     back_height_m: 0.0, leg_radius_m: 0.012}
  # bedroom
  - {type: box, name: bed, centre: [1.05, 1.0], size: [2.0, 1.5], z_min_m: 0.05, height_m: 0.5,
     colour: [200, 190, 220]}
  - {type: box, name: wardrobe, centre: [1.0, 2.66], size: [1.6, 0.6], height_m: 2.0,
     colour: [150, 120, 90]}
  - {type: box, name: nightstand, centre: [0.25, 2.0], size: [0.4, 0.4], height_m: 0.5,
     colour: [150, 120, 90]}
  # hallway
  - {type: box, name: shoe cabinet, centre: [3.45, 0.6], size: [0.4, 0.8], height_m: 1.0,
     colour: [150, 120, 90]}
  - {type: cylinder, name: coat stand base, group: coat stand, centre: [4.1, 2.6], radius_m: 0.18,
     height_m: 0.03, colour: [40, 40, 40]}
  - {type: cylinder, name: coat stand pole, group: coat stand, centre: [4.1, 2.6], radius_m: 0.02,
     z_min_m: 0.03, height_m: 1.7, colour: [40, 40, 40]}
