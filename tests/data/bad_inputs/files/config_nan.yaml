planner: {mu1: .nan}
