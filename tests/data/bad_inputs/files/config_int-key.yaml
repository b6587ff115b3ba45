planner: {1: 6}
