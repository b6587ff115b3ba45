planner: {mu1: true}
