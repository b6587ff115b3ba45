# Thesis figure 3.1: the simulated indoor environment of the mapping demonstration.
kind: demo
description: >-
  Mapping demonstration of thesis figure 3.1: a 14 m x 11 m room with a partition wall,
  a pillar, a table, cabinets and a wall stub; the target is in the north-east.
bounds: [0, 0, 14, 11]
resolution_m: 0.05
start: [2.5, 1.5, 90]
goal: [12.0, 9.0]
# fixed survey route (m) for measuring mapping quality: a tour of both halves of the room
route: [[1.2, 3.0], [1.2, 7.5], [4.0, 8.6], [6.6, 7.4], [6.6, 2.0], [10.8, 1.6],
        [12.6, 3.6], [10.2, 4.6], [10.2, 6.2], [12.0, 7.2], [12.0, 9.0]]
shapes:
  - {type: wall, from: [5, 0], to: [5, 6.5], thickness: 0.2}     # partition
  - {type: wall, from: [11, 5.5], to: [14, 5.5], thickness: 0.2}  # stub from the east wall
  - {type: circle, center: [9.0, 3.5], radius: 0.5}               # pillar
  - {type: rect, min: [8.0, 7.0], max: [10.0, 8.2]}               # table
  - {type: rect, min: [0.8, 9.8], max: [3.2, 11.0]}               # cabinets on the north wall
  - {type: rect, min: [2.0, 4.0], max: [3.0, 5.0]}                # box
