# Monte Carlo course D (thesis figure 5.13, table 5.1): concave traps.
kind: course
description: >-
  Course D: concave traps - two U-shaped traps open towards the south, a broken wall
  across the map (7 m segments with a 3 m gap in the middle and open ends) and two
  concave corners north of it.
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
  # broken wall across the map: open in the west, the middle and the east
  - {type: wall, from: [3, 13], to: [10, 13], thickness: 0.2}
  - {type: wall, from: [13, 13], to: [20, 13], thickness: 0.2}
  # concave corners north of it, opening south-west and south-east
  - {type: wall, from: [16, 15.5], to: [16, 20], thickness: 0.2}
  - {type: wall, from: [16.1, 15.5], to: [20, 15.5], thickness: 0.2}
  - {type: wall, from: [4, 16], to: [8, 16], thickness: 0.2}
  - {type: wall, from: [8, 15.9], to: [8, 18.5], thickness: 0.2}
  - {type: circle, center: [11.5, 15.0], radius: 0.5}
  - {type: rect, min: [1.0, 1.0], max: [2.0, 2.5]}
