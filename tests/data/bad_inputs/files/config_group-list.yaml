planner: [1, 2]
