# Thesis figures 5.3 and 5.9: three walls; the gap on the left is too narrow.
kind: scenario
description: >-
  Three walls (figures 5.3, 5.9): a barrier across the path with a 0.5 m gap on the
  left (narrower than the 0.54 m vehicle) and a 3.4 m passage on the right, behind a
  wall that turns north.
bounds: [0, 0, 14, 14]
resolution_m: 0.05
start: [6.0, 2.5, 90]
goal: [6.0, 12.0]
shapes:
  - {type: wall, from: [0, 8], to: [3.5, 8], thickness: 0.2}
  - {type: wall, from: [4.0, 8], to: [10.5, 8], thickness: 0.2}
  - {type: wall, from: [10.5, 7.9], to: [10.5, 11], thickness: 0.2}
