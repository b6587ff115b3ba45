bounds: [0, 0, 6]
