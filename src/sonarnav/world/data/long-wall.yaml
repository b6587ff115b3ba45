# Thesis figures 5.6 and 5.12: a long wall, open only at its far ends.
kind: scenario
description: >-
  Long wall (figures 5.6, 5.12): a 14.5 m wall between start and goal, open only at its
  ends - 9 m west and 5.5 m east of the goal, both more than twice the 2.5 m active-window
  radius from where the vehicle meets it; the goal is a little west of the start.
bounds: [0, 0, 24, 12]
resolution_m: 0.05
start: [12.5, 2.0, 90]
goal: [11.5, 10.0]
shapes:
  - {type: wall, from: [2.5, 6], to: [17.0, 6], thickness: 0.2}
