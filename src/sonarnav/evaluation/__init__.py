"""Evaluation: tasks, Monte Carlo experiments and executors, the results store, summaries,
the mapping survey and the benchmarks."""
