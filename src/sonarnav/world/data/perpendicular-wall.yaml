# Thesis figures 5.5 and 5.11: a short wall perpendicular to the path.
kind: scenario
description: >-
  Wall perpendicular to the path (figures 5.5, 5.11): a 4 m wall across the straight
  line from start to goal, the vehicle heading at its middle; passing left or right is
  equally good (the world is mirror-symmetric).
bounds: [0, 0, 12, 16]
resolution_m: 0.05
start: [6.0, 2.0, 90]
goal: [6.0, 14.0]
shapes:
  - {type: wall, from: [4, 8], to: [8, 8], thickness: 0.2}
