bounds: [true, 0, 6, 6]
