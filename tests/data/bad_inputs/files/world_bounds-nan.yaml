bounds: [0, 0, .nan, 6]
