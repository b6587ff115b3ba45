planner:
  mu1: ÿ
