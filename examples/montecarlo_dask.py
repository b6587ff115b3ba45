"""A Monte Carlo experiment on a Dask cluster: VFH and VFH* on random tasks of a course.

    python examples/montecarlo_dask.py                       # a LocalCluster on this machine
    python examples/montecarlo_dask.py --scheduler tcp://10.0.0.5:8786

A remote cluster's workers need sonarnav installed (``pip install 'sonarnav[dask]'``).
Episode seeds depend only on the experiment seed and the task, so the results are the
same on a cluster, a process pool or in one process. Results go into an SQLite DB
(``--db``, default a temporary file), one row per episode; ``sonarnav report DB`` reads it.
"""

import argparse
import tempfile
from pathlib import Path

from sonarnav import Config
from sonarnav.evaluation.experiment import open_executor, random_experiment, run_experiment
from sonarnav.evaluation.store import ResultStore
from sonarnav.evaluation.summary import success_table, summarize


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="tcp://HOST:PORT of a Dask scheduler (default: a LocalCluster)")
    parser.add_argument("--workers", type=int, default=2,
                        help="LocalCluster workers (ignored with --scheduler)")
    parser.add_argument("--world", default="course-b")
    parser.add_argument("--runs", type=int, default=10, help="random tasks")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--time-limit", type=float, default=180.0, help="seconds")
    parser.add_argument("--db", help="results DB (default: a temporary file)")
    args = parser.parse_args()

    config = Config().with_overrides([f"sim.time_limit_s={args.time_limit}"])
    experiment = random_experiment([args.world], ["vfh", "vfh-star"], n_tasks=args.runs,
                                   seed=args.seed, config=config)
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(args.db or Path(tmp) / "montecarlo.db")
        address = args.scheduler or "local"
        workers = None if args.scheduler else args.workers
        with open_executor(workers, dask=address) as executor, ResultStore(db) as store:
            ran = run_experiment(experiment, store, executor=executor, resume=True)
            rows = store.episodes(experiment.experiment_id)
        print(f"{ran} episodes on Dask ({address}), experiment {experiment.experiment_id}")
        print("\n".join(success_table(summarize(rows))))


if __name__ == "__main__":
    main()
