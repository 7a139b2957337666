# 34 m x 26 m building. West part (x 0-21): rooms R1-R3 south of an east-west corridor
# (y 8-10.4, 2.25 m clear), rooms R4-R6 north of it, and R7, R8 further north (entered from
# R4 and R6). East part (x 21-34): the main hall H (y 0-16, the corridor opens into it) and
# room R9 north of it. Islands (>= 0.9 m from walls and each other) stand in H, R3, R5, R7,
# R8 and R9; a cube sits in a corner of R1, a cube against the north wall of R7 and a
# barrier against the east wall of R9.
# Coordinates are wall centre lines (world frame, m); walls are 0.15 m thick.
name: map2
description: >-
  34 m x 26 m building (~850 m2 free): main hall, corridor and 9 rooms, 15 obstacles
  (5 persons, 5 cubes, 5 barriers, 12 of them islands), 41 UWB anchors at 0.5-2.3 m.
wall_height_m: 2.5
walls:
  # outer walls
  - {start: [0.0, 0.0], end: [34.0, 0.0]}
  - {start: [34.0, 0.0], end: [34.0, 26.0]}
  - {start: [34.0, 26.0], end: [0.0, 26.0]}
  - {start: [0.0, 26.0], end: [0.0, 0.0]}
  # corridor south side: doors into R1, R2, R3
  - start: [0.0, 8.0]
    end: [21.0, 8.0]
    doors:
      - {center_m: 3.5, width_m: 1.2}
      - {center_m: 10.5, width_m: 1.2}
      - {center_m: 17.5, width_m: 1.2}
  # corridor north side: doors into R4, R5, R6
  - start: [0.0, 10.4]
    end: [21.0, 10.4]
    doors:
      - {center_m: 3.5, width_m: 1.2}
      - {center_m: 10.5, width_m: 1.2}
      - {center_m: 17.5, width_m: 1.2}
  # R1 | R2 (door at y = 4), R2 | R3
  - start: [7.0, 0.0]
    end: [7.0, 8.0]
    doors: [{center_m: 4.0, width_m: 1.2}]
  - {start: [14.0, 0.0], end: [14.0, 8.0]}
  # R3 | hall (door at y = 4); the corridor opens into the hall between y 8 and 10.4
  - start: [21.0, 0.0]
    end: [21.0, 8.0]
    doors: [{center_m: 4.0, width_m: 1.2}]
  - {start: [21.0, 10.4], end: [21.0, 16.0]}
  # hall | R9 (door at x = 27.5)
  - start: [21.0, 16.0]
    end: [34.0, 16.0]
    doors: [{center_m: 6.5, width_m: 1.2}]
  # R4 | R5 | R6
  - {start: [7.0, 10.4], end: [7.0, 18.0]}
  - {start: [14.0, 10.4], end: [14.0, 18.0]}
  # R4, R5, R6 | R7, R8 (doors R4-R7 at x = 3.5, R6-R8 at x = 17.5)
  - start: [0.0, 18.0]
    end: [21.0, 18.0]
    doors: [{center_m: 3.5, width_m: 1.2}, {center_m: 17.5, width_m: 1.2}]
  # R7 | R8 (door at y = 22), R8 | R9 (door at y = 22)
  - start: [10.5, 18.0]
    end: [10.5, 26.0]
    doors: [{center_m: 4.0, width_m: 1.2}]
  - start: [21.0, 16.0]
    end: [21.0, 26.0]
    doors: [{center_m: 6.0, width_m: 1.2}]
obstacles:
  # hall, south row
  - {name: person_1, kind: person, position: [24.5, 4.0]}
  - {name: cube_1, kind: cube, position: [28.0, 4.0], yaw_deg: 20}
  - {name: barrier_1, kind: barrier, position: [31.5, 4.0], yaw_deg: 90}
  # hall, north row
  - {name: barrier_2, kind: barrier, position: [24.5, 12.0]}
  - {name: person_2, kind: person, position: [28.0, 12.0]}
  - {name: cube_2, kind: cube, position: [31.5, 12.0]}
  # R9
  - {name: cube_3, kind: cube, position: [25.0, 21.0], yaw_deg: 45}
  - {name: person_3, kind: person, position: [30.0, 21.5]}
  - {name: barrier_3, kind: barrier, position: [33.875, 21.0], yaw_deg: 90}
  # R1 corner, R3, R5, R7, R8
  - {name: cube_4, kind: cube, position: [0.575, 0.575]}
  - {name: person_4, kind: person, position: [17.5, 3.0]}
  - {name: barrier_4, kind: barrier, position: [10.5, 14.2]}
  - {name: person_5, kind: person, position: [3.0, 22.0]}
  - {name: cube_5, kind: cube, position: [5.25, 25.425]}
  - {name: barrier_5, kind: barrier, position: [15.75, 22.0], yaw_deg: 45}
anchors:
  - {id: 0, position: [0.125, 4.0, 2.3]}
  - {id: 1, position: [10.5, 0.125, 0.5]}
  - {id: 2, position: [27.5, 0.125, 2.0]}
  - {id: 3, position: [33.875, 8.0, 1.5]}
  - {id: 4, position: [33.875, 24.5, 0.8]}
  - {id: 5, position: [15.75, 25.875, 2.2]}
  - {id: 6, position: [0.125, 22.0, 1.0]}
  - {id: 7, position: [12.5, 10.275, 1.8]}
  - {id: 8, position: [33.875, 10.42, 2.29]}
  - {id: 9, position: [33.875, 5.24, 2.28]}
  - {id: 10, position: [31.87, 25.875, 2.27]}
  - {id: 11, position: [24.69, 25.875, 1.2]}
  - {id: 12, position: [18.54, 25.875, 2.26]}
  - {id: 13, position: [4.18, 25.875, 2.25]}
  - {id: 14, position: [2.13, 25.875, 2.24]}
  - {id: 15, position: [33.875, 17.65, 1.79]}
  - {id: 16, position: [20.875, 23.81, 2.23]}
  - {id: 17, position: [3.15, 0.125, 1.19]}
  - {id: 18, position: [13.41, 0.125, 2.22]}
  - {id: 19, position: [0.125, 24.89, 1.81]}
  - {id: 20, position: [17.51, 0.125, 2.21]}
  - {id: 21, position: [13.875, 5.68, 1.21]}
  - {id: 22, position: [16.75, 17.875, 0.6]}
  - {id: 23, position: [18.25, 7.875, 0.59]}
  - {id: 24, position: [10.5, 17.875, 2.19]}
  - {id: 25, position: [5.29, 17.875, 0.61]}
  - {id: 26, position: [8.42, 17.875, 2.18]}
  - {id: 27, position: [12.58, 17.875, 2.17]}
  - {id: 28, position: [20.875, 14.84, 2.16]}
  - {id: 29, position: [2.75, 17.875, 2.15]}
  - {id: 30, position: [20.875, 3.25, 2.14]}
  - {id: 31, position: [7.125, 14.73, 1.78]}
  - {id: 32, position: [18.25, 10.525, 2.13]}
  - {id: 33, position: [5.2, 0.125, 1.82]}
  - {id: 34, position: [2.75, 10.525, 1.18]}
  - {id: 35, position: [14.125, 2.32, 2.12]}
  - {id: 36, position: [12.38, 25.875, 1.77]}
  - {id: 37, position: [0.125, 6.28, 0.58]}
  - {id: 38, position: [33.875, 12.48, 1.83]}
  - {id: 39, position: [6.875, 12.6, 1.76]}
  - {id: 40, position: [11.25, 7.875, 1.84]}
starts:
  - {x: 1.5, y: 9.2, yaw_deg: 0}
  - {x: 19.5, y: 9.2, yaw_deg: 180}
  - {x: 2.0, y: 6.0, yaw_deg: -90}
  - {x: 12.5, y: 2.0, yaw_deg: 90}
  - {x: 15.5, y: 6.0, yaw_deg: 0}
  - {x: 27.5, y: 8.5, yaw_deg: 90}
  - {x: 27.5, y: 24.0, yaw_deg: -90}
  - {x: 8.0, y: 24.0, yaw_deg: 180}
  - {x: 12.0, y: 16.5, yaw_deg: 45}
  - {x: 2.0, y: 12.5, yaw_deg: -45}
tour:
  - [3.5, 9.2]
  - [3.5, 4.0]     # R1
  - [10.5, 4.0]    # through the R1|R2 door into R2
  - [10.5, 9.2]
  - [17.5, 9.2]
  - [17.5, 5.5]    # R3
  - [19.5, 4.0]
  - [22.5, 4.0]    # through the R3|hall door
  - [22.5, 1.5]    # hall: serpentine around the two rows of islands
  - [32.7, 1.5]
  - [32.7, 8.5]
  - [22.5, 8.5]
  - [22.5, 14.5]
  - [27.5, 14.5]
  - [27.5, 18.5]   # R9 through its door
  - [32.0, 18.5]
  - [32.0, 24.0]
  - [23.0, 24.0]
  - [23.0, 22.0]
  - [19.0, 22.0]   # R8 through the R9|R8 door
  - [19.0, 24.5]
  - [12.5, 24.5]
  - [12.5, 22.0]
  - [6.0, 22.0]    # R7 through the R8|R7 door
  - [6.0, 20.0]
  - [3.5, 20.0]
  - [3.5, 14.2]    # R4 through the R7|R4 door
  - [3.5, 9.2]     # corridor
  - [10.5, 9.2]
  - [10.5, 12.6]   # R5: loop around the barrier
  - [12.8, 12.6]
  - [12.8, 16.3]
  - [8.2, 16.3]
  - [8.2, 12.6]
  - [10.5, 12.6]
  - [10.5, 9.2]
  - [17.5, 9.2]
  - [17.5, 14.2]   # R6
