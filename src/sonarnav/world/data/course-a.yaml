# Monte Carlo course A (thesis figure 5.13, table 5.1): rooms with doorways.
kind: course
description: >-
  Course A: four furnished rooms of about 10 m x 10 m, connected by 1.6 m doorways in
  the cross-shaped dividing walls, plus a small store room with its own doorway.
bounds: [0, 0, 20, 20]
resolution_m: 0.05
start: [2.0, 2.0, 45]
goal: [18.0, 18.0]
shapes:
  # dividing walls (x = 10 and y = 10) with two doorways each
  - {type: wall, from: [10, 0], to: [10, 4.0], thickness: 0.2}
  - {type: wall, from: [10, 5.6], to: [10, 14.0], thickness: 0.2}
  - {type: wall, from: [10, 15.6], to: [10, 20], thickness: 0.2}
  - {type: wall, from: [0, 10], to: [3.0, 10], thickness: 0.2}
  - {type: wall, from: [4.6, 10], to: [15.0, 10], thickness: 0.2}
  - {type: wall, from: [16.6, 10], to: [20, 10], thickness: 0.2}
  # store room in the north-west room, doorway facing east
  - {type: wall, from: [0, 16], to: [4.5, 16], thickness: 0.2}
  - {type: wall, from: [4.5, 16.1], to: [4.5, 16.9], thickness: 0.2}
  - {type: wall, from: [4.5, 18.5], to: [4.5, 20], thickness: 0.2}
  # south-west room
  - {type: rect, min: [3.0, 4.0], max: [5.0, 5.5]}
  - {type: circle, center: [7.5, 7.5], radius: 0.4}
  # south-east room
  - {type: circle, center: [15.0, 5.0], radius: 0.8}
  - {type: rect, min: [17.5, 1.0], max: [19.0, 2.5]}
  - {type: rect, min: [12.0, 7.5], max: [13.5, 9.9]}
  # north-west room
  - {type: rect, min: [6.0, 12.5], max: [8.0, 13.5]}
  - {type: circle, center: [2.5, 12.5], radius: 0.4}
  # north-east room
  - {type: rect, min: [13.0, 13.0], max: [15.0, 14.0]}
  - {type: circle, center: [17.5, 16.5], radius: 0.5}
  - {type: wall, from: [12.5, 17.0], to: [12.5, 20], thickness: 0.2}
