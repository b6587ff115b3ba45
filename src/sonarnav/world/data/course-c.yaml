# Monte Carlo course C (thesis figure 5.13, table 5.1): corridors and corners.
kind: course
description: >-
  Course C: a floor of solid blocks (closed rooms) separated by 1.6-2.5 m corridors
  with right-angle corners, an L-shaped block and a dead-end corridor in the east.
bounds: [0, 0, 22, 18]
resolution_m: 0.05
start: [1.0, 1.0, 0]
goal: [15.0, 13.0]
shapes:
  - {type: rect, min: [2.0, 2.0], max: [9.0, 6.0]}
  - {type: rect, min: [11.0, 2.0], max: [20.0, 5.0]}
  - {type: polygon, points: [[2, 8], [6, 8], [6, 13], [4.4, 13], [4.4, 16], [2, 16]]}
  - {type: rect, min: [8.0, 8.0], max: [14.0, 12.0]}
  - {type: rect, min: [16.0, 7.0], max: [20.0, 15.5]}
  - {type: rect, min: [7.0, 14.0], max: [14.0, 16.0]}
  - {type: rect, min: [20.0, 12.0], max: [22.0, 18.0]}
