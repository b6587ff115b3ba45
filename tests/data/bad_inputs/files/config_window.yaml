planner: {window_cells: 1001}
