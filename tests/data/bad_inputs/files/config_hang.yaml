planner: {n_g: 12, max_expansions: 0}
