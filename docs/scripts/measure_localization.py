"""Success, collisions and pose error of vfh-star and vfh-star-global flying on each pose
estimator (localization.method) on courses A-D x 25 tasks, with the optical-flow
odometry; paired with the known pose (same tasks, same noise seeds) by McNemar's exact
test. Every experiment runs through `sonarnav montecarlo --resume`, one results DB per
method (OUT/localization-METHOD.db), so the script resumes where it stopped. Prints a
markdown table. `--tasks FILE` flies a tasks CSV instead of the courses (e.g. generated
offices), `--benchmark barn` the BARN worlds by their rules.

    python docs/scripts/measure_localization.py [--runs 25] [--out out]
    python docs/scripts/measure_localization.py --tasks g/tasks.csv \
        --planners vfh-star-global --out g
    python docs/scripts/measure_localization.py --benchmark barn \
        --planners vfh-star-global --out barn
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from collections import defaultdict

import numpy as np
from scipy.stats import binomtest

from sonarnav.evaluation.store import ResultStore

METHODS = ("truth", "dead-reckoning", "nn-correction", "particle-filter")
PLANNERS = ("vfh-star", "vfh-star-global")
WORLDS = ("course-a", "course-b", "course-c", "course-d")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=25, help="tasks per course (25)")
    parser.add_argument("--out", default="out", help="folder of the results DBs (out)")
    parser.add_argument("--workers", default="2", help="worker processes (2)")
    parser.add_argument("--methods", nargs="+", default=list(METHODS))
    parser.add_argument("--planners", nargs="+", default=list(PLANNERS))
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--tasks", help="a tasks CSV instead of the courses")
    source.add_argument("--benchmark", choices=["barn"], help="a benchmark's tasks and rules")
    args = parser.parse_args()
    tasks = (["--tasks", args.tasks] if args.tasks else
             ["--benchmark", args.benchmark] if args.benchmark else
             ["--worlds", *WORLDS, "--runs", str(args.runs)])
    rows = {}
    for method in args.methods:
        db = f"{args.out}/localization-{method}.db"
        command = ["sonarnav", "montecarlo", *tasks, "--planners", *args.planners,
                   "--db", db, "--workers", args.workers,
                   "--resume", "--json", "--set", f"localization.method={method}"]
        print(" ".join(command), file=sys.stderr, flush=True)
        result = subprocess.run(command, check=True, capture_output=True, text=True)
        with ResultStore(db, create=False) as store:
            rows[method] = store.episodes(json.loads(result.stdout)["experiment_id"])
    print(table(rows, args.planners))


def table(rows: dict[str, list[dict]], planners=PLANNERS) -> str:
    """Per planner and method: reached, collisions, ATE mean/median, final error median,
    McNemar p against the known pose."""
    lines = ["| planner | localization | reached | collisions | ATE mean · median (m) | "
             "final error median (m) | McNemar p vs truth |",
             "|---|---|---|---|---|---|---|"]
    reached = {m: {(r["planner"], r["task_id"], r["run"]): r["outcome"] == "reached"
                   for r in rs} for m, rs in rows.items()}
    for planner in planners:
        for method, rs in rows.items():
            mine = [r for r in rs if r["planner"] == planner]
            n, k = len(mine), sum(r["outcome"] == "reached" for r in mine)
            collisions = sum(r["outcome"] == "collision" for r in mine)
            ate = [r["ate_rmse_m"] for r in mine]
            final = [r["pose_error_final_m"] for r in mine]
            p = "—"
            if method != "truth" and "truth" in reached:
                pairs = defaultdict(list)
                for key, ok in reached[method].items():
                    if key[0] == planner and key in reached["truth"]:
                        pairs[(reached["truth"][key], ok)].append(key)
                only_truth, only_this = len(pairs[(True, False)]), len(pairs[(False, True)])
                p = (f"{binomtest(only_truth, only_truth + only_this).pvalue:.3g}"
                     if only_truth + only_this else "1")
            lines.append(f"| {planner} | {method} | {k}/{n} ({100 * k / n:.0f} %) | "
                         f"{collisions} | {np.mean(ate):.3f} · {np.median(ate):.3f} | "
                         f"{np.median(final):.3f} | {p} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
