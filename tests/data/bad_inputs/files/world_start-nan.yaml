bounds: [0, 0, 6, 6]
start: [.nan, 1]
