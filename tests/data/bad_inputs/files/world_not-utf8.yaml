name: café
bounds: [0, 0, 6, 6]
