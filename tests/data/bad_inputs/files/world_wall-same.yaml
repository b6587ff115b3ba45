bounds: [0, 0, 6, 6]
start: [1, 1, 0]
goal: [5, 5]
shapes: [{type: wall, from: [1, 1], to: [1, 1]}]
