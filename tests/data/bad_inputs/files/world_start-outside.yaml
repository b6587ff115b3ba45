bounds: [0, 0, 6, 6]
start: [7, 1]
