# A 4 m x 4 m room dominated by table and chair legs (inner wall faces at 0 and 4).
format: floorbot-world/1
name: table_legs
description: A 4 m x 4 m room crowded with tables, chairs and stools on thin legs.
start: [2.0, 2.2, 0.0]
floor:
  material: texture
  colour: [180, 170, 150]
walls:
  - name: walls
    points: [[-0.05, -0.05], [4.05, -0.05], [4.05, 4.05], [-0.05, 4.05]]
    closed: true
    thickness_m: 0.1
furniture:
  - {type: table, name: table a, centre: [1.2, 1.2], size: [1.2, 0.8]}
  - {type: chair, name: chair a1, centre: [0.9, 0.55], yaw_deg: 90}
  - {type: chair, name: chair a2, centre: [1.5, 0.55], yaw_deg: 90}
  - {type: chair, name: chair a3, centre: [0.9, 1.85], yaw_deg: -90}
  - {type: chair, name: chair a4, centre: [1.5, 1.85], yaw_deg: -90}
  - {type: table, name: table b, centre: [3.0, 2.9], size: [0.9, 0.9]}
  - {type: chair, name: chair b1, centre: [2.3, 2.9], yaw_deg: 0}
  - {type: chair, name: chair b2, centre: [3.7, 2.9], yaw_deg: 180}
  - {type: chair, name: stool 1, centre: [2.6, 1.0], size: [0.35, 0.35], seat_height_m: 0.7,
     back_height_m: 0.0, leg_radius_m: 0.012}
  - {type: chair, name: stool 2, centre: [3.3, 1.0], size: [0.35, 0.35], seat_height_m: 0.7,
     back_height_m: 0.0, leg_radius_m: 0.012}
  - {type: table, name: desk, centre: [1.0, 3.6], size: [1.2, 0.6], height_m: 0.75,
     leg_radius_m: 0.015}
  - {type: chair, name: desk chair, centre: [1.0, 3.05], yaw_deg: 90}
  - {type: cylinder, name: lamp base, group: floor lamp, centre: [3.6, 0.4], radius_m: 0.12,
     height_m: 0.02, colour: [40, 40, 40]}
  - {type: cylinder, name: lamp pole, group: floor lamp, centre: [3.6, 0.4], radius_m: 0.012,
     z_min_m: 0.02, height_m: 1.6, colour: [40, 40, 40]}
