bounds: [0, 0, 6, 6]
start: [3, 3]
goal: [5, 5]
shapes: [{type: circle, center: [3, 3], radius: 1}]
