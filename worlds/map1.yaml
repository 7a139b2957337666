# 20 m x 14.7 m floor: an east-west corridor (2.05 m clear) with two rooms south of it and
# three rooms north of it; the two south rooms also share a door. No free-standing obstacles.
# Coordinates are wall centre lines (world frame, m); walls are 0.15 m thick.
name: map1
description: >-
  Five rooms and an east-west corridor (20 m x 14.7 m, ~280 m2 free), 1.2 m doorways,
  no free-standing obstacles; 23 UWB anchors on the walls at 0.5-2.3 m (>= 4 in sight almost everywhere).
wall_height_m: 2.5
walls:
  # outer walls
  - {start: [0.0, 0.0], end: [20.0, 0.0]}
  - {start: [20.0, 0.0], end: [20.0, 14.7]}
  - {start: [20.0, 14.7], end: [0.0, 14.7]}
  - {start: [0.0, 14.7], end: [0.0, 0.0]}
  # corridor, south side: doors into rooms A (x 0-10) and B (x 10-20)
  - start: [0.0, 6.0]
    end: [20.0, 6.0]
    doors: [{center_m: 5.0, width_m: 1.2}, {center_m: 15.0, width_m: 1.2}]
  # corridor, north side: doors into rooms C (x 0-7), D (x 7-13), E (x 13-20)
  - start: [0.0, 8.2]
    end: [20.0, 8.2]
    doors:
      - {center_m: 3.5, width_m: 1.2}
      - {center_m: 10.0, width_m: 1.2}
      - {center_m: 16.5, width_m: 1.2}
  # room A | room B, with a door at y = 3
  - start: [10.0, 0.0]
    end: [10.0, 6.0]
    doors: [{center_m: 3.0, width_m: 1.2}]
  # room C | room D | room E
  - {start: [7.0, 8.2], end: [7.0, 14.7]}
  - {start: [13.0, 8.2], end: [13.0, 14.7]}
obstacles: []
anchors:
  - {id: 0, position: [5.0, 0.125, 2.3]}
  - {id: 1, position: [19.875, 3.0, 0.5]}
  - {id: 2, position: [15.0, 14.575, 1.8]}
  - {id: 3, position: [0.125, 11.0, 1.2]}
  - {id: 4, position: [12.0, 6.125, 2.0]}
  - {id: 5, position: [1.5, 8.075, 0.8]}
  - {id: 6, position: [0.125, 1.11, 0.6]}
  - {id: 7, position: [15.75, 5.875, 2.29]}
  - {id: 8, position: [4.25, 5.875, 1.19]}
  - {id: 9, position: [11.57, 0.125, 1.21]}
  - {id: 10, position: [10.0, 6.125, 1.18]}
  - {id: 11, position: [0.125, 13.59, 2.28]}
  - {id: 12, position: [19.875, 12.55, 0.59]}
  - {id: 13, position: [6.875, 12.51, 0.61]}
  - {id: 14, position: [17.25, 8.325, 2.27]}
  - {id: 15, position: [4.25, 8.325, 1.79]}
  - {id: 16, position: [9.25, 8.325, 2.26]}
  - {id: 17, position: [12.875, 9.33, 0.58]}
  - {id: 18, position: [7.125, 10.39, 1.81]}
  - {id: 19, position: [18.88, 14.575, 1.22]}
  - {id: 20, position: [0.125, 4.23, 1.78]}
  - {id: 21, position: [7.39, 14.575, 1.17]}
  - {id: 22, position: [10.125, 3.75, 1.82]}
starts:
  - {x: 1.5, y: 7.1, yaw_deg: 0}
  - {x: 12.0, y: 7.1, yaw_deg: 180}
  - {x: 18.5, y: 7.1, yaw_deg: 90}
  - {x: 2.5, y: 2.0, yaw_deg: 45}
  - {x: 7.0, y: 4.5, yaw_deg: -90}
  - {x: 17.0, y: 2.0, yaw_deg: 135}
  - {x: 12.5, y: 4.5, yaw_deg: 0}
  - {x: 2.0, y: 12.5, yaw_deg: -45}
  - {x: 10.0, y: 12.0, yaw_deg: 90}
  - {x: 16.0, y: 12.5, yaw_deg: 180}
tour:
  - [3.5, 7.1]
  - [3.5, 11.45]   # room C through its door
  - [3.5, 7.1]
  - [5.0, 7.1]
  - [5.0, 3.0]     # room A
  - [15.0, 3.0]    # through the A|B door into room B
  - [15.0, 7.1]
  - [16.5, 7.1]
  - [16.5, 11.45]  # room E
  - [16.5, 7.1]
  - [10.0, 7.1]
  - [10.0, 11.45]  # room D
