# Monte Carlo course B (thesis figure 5.13, table 5.1): a cluttered field.
kind: course
description: >-
  Course B: a 20 m x 20 m hall cluttered with pillars, boxes and short slanted walls on
  a jittered 3 m lattice (gaps of at least 1.3 m).
bounds: [0, 0, 20, 20]
resolution_m: 0.05
start: [1.5, 1.5, 45]
goal: [18.5, 18.5]
shapes:
  - {type: circle, center: [2.87, 5.87], radius: 0.22}
  - {type: wall, from: [1.27, 8.22], to: [3.45, 8.56], thickness: 0.2}
  - {type: circle, center: [2.68, 11.18], radius: 0.47}
  - {type: circle, center: [2.91, 14.37], radius: 0.22}
  - {type: rect, min: [2.13, 16.79], max: [3.00, 17.66]}
  - {type: circle, center: [5.94, 2.17], radius: 0.21}
  - {type: circle, center: [5.75, 4.90], radius: 0.26}
  - {type: rect, min: [4.85, 8.43], max: [5.73, 9.31]}
  - {type: wall, from: [4.90, 11.01], to: [5.97, 12.70], thickness: 0.2}
  - {type: wall, from: [4.44, 14.46], to: [6.57, 14.56], thickness: 0.2}
  - {type: circle, center: [5.00, 17.91], radius: 0.32}
  - {type: wall, from: [9.67, 1.89], to: [8.38, 3.25], thickness: 0.2}
  - {type: wall, from: [9.00, 4.87], to: [8.44, 6.05], thickness: 0.2}
  - {type: circle, center: [8.73, 8.66], radius: 0.26}
  - {type: circle, center: [8.37, 11.86], radius: 0.38}
  - {type: circle, center: [9.03, 15.09], radius: 0.25}
  - {type: circle, center: [8.76, 17.92], radius: 0.34}
  - {type: rect, min: [11.67, 1.90], max: [12.43, 2.66]}
  - {type: circle, center: [11.66, 6.02], radius: 0.50}
  - {type: wall, from: [10.94, 8.28], to: [11.31, 9.50], thickness: 0.2}
  - {type: wall, from: [11.99, 11.17], to: [11.87, 12.62], thickness: 0.2}
  - {type: wall, from: [12.16, 14.26], to: [10.82, 14.87], thickness: 0.2}
  - {type: wall, from: [10.81, 16.53], to: [12.07, 17.41], thickness: 0.2}
  - {type: circle, center: [15.01, 2.97], radius: 0.40}
  - {type: circle, center: [14.93, 5.30], radius: 0.38}
  - {type: circle, center: [14.78, 8.50], radius: 0.20}
  - {type: wall, from: [13.45, 10.71], to: [14.45, 11.45], thickness: 0.2}
  - {type: circle, center: [14.16, 14.62], radius: 0.31}
  - {type: circle, center: [14.40, 17.72], radius: 0.31}
  - {type: circle, center: [17.75, 2.31], radius: 0.46}
  - {type: circle, center: [17.51, 5.77], radius: 0.35}
  - {type: circle, center: [16.96, 7.95], radius: 0.45}
  - {type: circle, center: [16.92, 11.57], radius: 0.42}
  - {type: circle, center: [17.53, 14.58], radius: 0.27}
