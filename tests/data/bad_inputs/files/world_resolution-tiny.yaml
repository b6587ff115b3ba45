bounds: [0, 0, 6, 6]
resolution_m: 1.0e-06
