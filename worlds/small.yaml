# Two rooms (8 m x 5 m) joined by one doorway, one cube in the east room.
# Coordinates are wall centre lines (world frame, m); walls are 0.15 m thick.
name: small
description: Two-room 8 m x 5 m world with one 1.2 m doorway and one cube; for fast integration tests.
wall_height_m: 2.5
walls:
  - {start: [0.0, 0.0], end: [8.0, 0.0]}
  - {start: [8.0, 0.0], end: [8.0, 5.0]}
  - {start: [8.0, 5.0], end: [0.0, 5.0]}
  - {start: [0.0, 5.0], end: [0.0, 0.0]}
  - start: [4.0, 0.0]
    end: [4.0, 5.0]
    doors: [{center_m: 2.5, width_m: 1.2}]
obstacles:
  - {name: cube_1, kind: cube, position: [6.0, 2.5]}
anchors:
  - {id: 0, position: [0.125, 1.0, 2.0]}
  - {id: 1, position: [6.0, 0.125, 2.3]}
  - {id: 2, position: [7.875, 4.0, 0.6]}
  - {id: 3, position: [2.0, 4.875, 1.4]}
  - {id: 4, position: [0.125, 3.71, 1.2]}
  - {id: 5, position: [7.875, 1.29, 1.8]}
  - {id: 6, position: [2.32, 0.125, 0.59]}
  - {id: 7, position: [4.125, 3.25, 1.19]}
starts:
  - {x: 1.5, y: 2.5, yaw_deg: 0}
  - {x: 1.0, y: 1.0, yaw_deg: 45}
  - {x: 3.0, y: 1.0, yaw_deg: 90}
  - {x: 3.0, y: 4.0, yaw_deg: 180}
  - {x: 1.0, y: 4.0, yaw_deg: -45}
  - {x: 2.3, y: 3.3, yaw_deg: -90}
  - {x: 4.9, y: 0.9, yaw_deg: 0}
  - {x: 7.1, y: 0.9, yaw_deg: 90}
  - {x: 7.1, y: 4.1, yaw_deg: 180}
  - {x: 4.9, y: 4.1, yaw_deg: -90}
tour:
  - [4.8, 2.5]
  - [4.8, 1.0]
  - [7.2, 1.0]
  - [7.2, 4.0]
  - [4.8, 4.0]
