# Monte Carlo course D (thesis figure 5.13, table 5.1): concave traps and long walls.
kind: course
description: >-
  Course D: two U-shaped traps open towards the south, a 21 m wall across the map
  that is open only at its west end, and a concave corner north of it.
bounds: [0, 0, 24, 20]
resolution_m: 0.05
start: [11.0, 1.5, 90]
goal: [12.0, 17.0]
shapes:
  # west U-trap, open to the south
  - {type: wall, from: [4, 5], to: [4, 10], thickness: 0.2}
  - {type: wall, from: [3.9, 10], to: [9.1, 10], thickness: 0.2}
  - {type: wall, from: [9, 10], to: [9, 5], thickness: 0.2}
  # east U-trap, open to the south
  - {type: wall, from: [14, 4], to: [14, 9], thickness: 0.2}
  - {type: wall, from: [13.9, 9], to: [20.1, 9], thickness: 0.2}
  - {type: wall, from: [20, 9], to: [20, 4], thickness: 0.2}
  # long wall from the east border, open in the west
  - {type: wall, from: [3, 13], to: [24, 13], thickness: 0.2}
  # concave corner north of the long wall
  - {type: wall, from: [16, 15], to: [16, 20], thickness: 0.2}
  - {type: wall, from: [16.1, 15], to: [20, 15], thickness: 0.2}
  - {type: circle, center: [7.0, 16.5], radius: 0.5}
  - {type: rect, min: [1.0, 1.0], max: [2.0, 2.5]}
