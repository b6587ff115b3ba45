bounds: [0, 0, .inf, 6]
