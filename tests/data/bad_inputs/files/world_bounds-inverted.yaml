bounds: [6, 0, 0, 6]
