planner: {mu_1: 6}
