planner:
  mu1: 5
 mu2: [
