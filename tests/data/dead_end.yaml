kind: map
description: a dead-end room whose only door (1.2 m) faces away from the goal (tests of vfh-star-global)
bounds: [0, 0, 12, 13]
resolution_m: 0.05
start: [6.0, 6.5, 90]
goal: [6.0, 11.0]
shapes:
  - {type: wall, from: [3.5, 8.5], to: [8.5, 8.5], thickness: 0.15}
  - {type: wall, from: [3.5, 4.0], to: [3.5, 8.5], thickness: 0.15}
  - {type: wall, from: [8.5, 4.0], to: [8.5, 8.5], thickness: 0.15}
  - {type: wall, from: [3.5, 4.0], to: [5.4, 4.0], thickness: 0.15}
  - {type: wall, from: [6.6, 4.0], to: [8.5, 4.0], thickness: 0.15}
