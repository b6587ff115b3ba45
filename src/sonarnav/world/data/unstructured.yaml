# Thesis figures 5.1 and 5.7: an unstructured field of obstacles.
kind: scenario
description: >-
  Unstructured field (figures 5.1, 5.7): round and angular obstacles and slanted wall
  pieces scattered between a south-west start and a north-east goal.
bounds: [0, 0, 16, 16]
resolution_m: 0.05
start: [2.0, 2.0, 45]
goal: [14.0, 14.0]
shapes:
  - {type: circle, center: [4.5, 5.0], radius: 0.8}
  - {type: wall, from: [6.5, 2.5], to: [9.0, 4.0], thickness: 0.3}
  - {type: polygon, points: [[7.0, 6.5], [9.0, 7.0], [8.6, 9.0], [6.6, 8.4]]}
  - {type: wall, from: [2.5, 8.5], to: [4.5, 11.0], thickness: 0.3}
  - {type: circle, center: [11.5, 5.0], radius: 1.0}
  - {type: polygon, points: [[10.5, 9.5], [12.8, 10.0], [11.2, 12.0]]}
  - {type: rect, min: [5.5, 12.0], max: [7.2, 13.5]}
  - {type: circle, center: [14.0, 8.5], radius: 0.6}
  - {type: wall, from: [8.5, 12.5], to: [9.5, 15.0], thickness: 0.3}
  - {type: rect, min: [12.5, 1.5], max: [14.0, 2.5]}
  - {type: circle, center: [3.0, 14.0], radius: 0.5}
