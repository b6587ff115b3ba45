planner: {n_g: 2.5}
