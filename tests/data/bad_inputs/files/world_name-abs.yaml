name: /tmp/x
bounds: [0, 0, 6, 6]
start: [1, 1, 0]
goal: [5, 5]
