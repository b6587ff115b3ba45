"""Measure what each addition to the thesis does to Table 5.1 (docs/additions.md).

For every parameter of ``config.THESIS_LITERAL``, the Table 5.1 experiment (VFH and VFH*,
courses A–D, 25 random tasks each, seed 0) runs with the default parameters but that one
addition turned off; the default and thesis-literal presets run too. Every run uses the
same tasks and noise seeds. Results go to one SQLite DB (resumable: run the script again
to continue) and a markdown table is printed.

    python docs/scripts/measure_additions.py [--runs 25] [--db additions.db] [--workers 2]
"""

from __future__ import annotations

import argparse

from sonarnav.config import PRESETS, THESIS_LITERAL
from sonarnav.evaluation.experiment import open_executor, random_experiment, run_experiment
from sonarnav.evaluation.store import ResultStore
from sonarnav.evaluation.summary import summarize

COURSES = ("course-a", "course-b", "course-c", "course-d")
PLANNERS = ("vfh", "vfh-star")


def variants() -> dict[str, object]:
    """Label → Config: both presets, and the default with one addition off."""
    out = {"default": PRESETS["default"], "thesis-literal": PRESETS["thesis-literal"]}
    for key, value in THESIS_LITERAL.items():
        out[f"{key}={str(value).lower()}"] = PRESETS["default"].with_overrides(
            [f"{key}={str(value).lower()}"])
    return out


def cell(stats: dict) -> str:
    """``successes/episodes · collisions, trapped``."""
    return (f"{stats['successes']}/{stats['episodes']} · {stats['collisions']} coll., "
            f"{stats['trapped']} trapped")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--runs", type=int, default=25, help="tasks per course")
    parser.add_argument("--db", default="additions.db", help="results DB")
    parser.add_argument("--workers", type=int, default=None, help="worker processes")
    args = parser.parse_args()
    rows = []
    with ResultStore(args.db) as store, open_executor(args.workers) as executor:
        for label, config in variants().items():
            experiment = random_experiment(COURSES, PLANNERS, n_tasks=args.runs, seed=0,
                                           config=config)
            run_experiment(experiment, store, executor=executor, resume=True)
            summary = summarize(store.episodes(experiment.experiment_id))
            rows.append((label, *(cell(summary["planners"][p]) for p in PLANNERS)))
    print("| run | VFH | VFH* |\n|---|---|---|")
    for label, vfh, star in rows:
        print(f"| `{label}` | {vfh} | {star} |")


if __name__ == "__main__":
    main()
