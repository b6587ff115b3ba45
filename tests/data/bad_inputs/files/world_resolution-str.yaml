bounds: [0, 0, 6, 6]
resolution_m: fine
