bounds: [0, 0, 6, 6]
goal: [1, -1]
