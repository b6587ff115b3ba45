planner:
  mu1: &x 6
  mu1_proj: *x
