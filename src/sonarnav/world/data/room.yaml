# Thesis figures 5.2 and 5.8: a room type environment with a round object.
kind: scenario
description: >-
  Room type environment (figures 5.2, 5.8): two rooms joined by a 2.5 m doorway; a
  round table of radius 1.2 m stands just past the doorway, between it and the goal.
bounds: [0, 0, 14, 12]
resolution_m: 0.05
start: [2.5, 3.0, 0]
goal: [12.5, 6.0]
shapes:
  - {type: wall, from: [7, 0], to: [7, 4.5], thickness: 0.2}
  - {type: wall, from: [7, 7], to: [7, 12], thickness: 0.2}
  - {type: circle, center: [10.0, 5.75], radius: 1.2}           # the round object
  - {type: rect, min: [3.5, 5.5], max: [5.0, 6.5]}              # desk
  - {type: rect, min: [1.5, 9.0], max: [4.0, 10.5]}             # sofa
  - {type: rect, min: [11.5, 0.0], max: [14.0, 1.5]}            # counter
  - {type: rect, min: [11.0, 10.0], max: [14.0, 12.0]}          # shelves
