planner: {mu1: lots}
