# Thesis figures 5.4 and 5.10: start in close quarters in the north-east corner.
kind: scenario
description: >-
  Close quarters (figures 5.4, 5.10): the vehicle starts in the north-east corner
  between three small obstacles, heading at the nearest one 0.69 m away; 1.4 m gaps
  lead out to an open field and the goal in the south-west.
bounds: [0, 0, 12, 12]
resolution_m: 0.05
start: [10.6, 10.6, -135]
goal: [2.0, 2.0]
shapes:
  - {type: circle, center: [9.9, 9.9], radius: 0.3}            # straight ahead
  - {type: rect, min: [7.6, 10.2], max: [8.2, 10.8]}
  - {type: rect, min: [10.2, 7.6], max: [10.8, 8.2]}
  - {type: wall, from: [3.0, 7.0], to: [6.5, 7.0], thickness: 0.2}
  - {type: rect, min: [5.0, 3.0], max: [6.5, 4.5]}
  - {type: circle, center: [2.5, 4.5], radius: 0.5}
  - {type: circle, center: [7.5, 6.0], radius: 0.4}
