bounds: [a, b, c, d]
