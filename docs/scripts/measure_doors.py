"""Fly through a door: VFH* and VFH* that looks again, on the thesis's voting and on arc
carving (``grid.model``).

The door worlds of ``evaluation.map_probes`` (a 0.2 m wall at y = 6 m, one door at
x = 4 m); the task starts 4 m below the wall (x = 2 … 6 m, facing north) and ends 2.5 m
beyond the door, at (4, 8.5). One seed per task. Prints a markdown table of outcomes
(reached / collision / trapped / timeout) per planner, model and door width.

    python docs/scripts/measure_doors.py [--widths 0.9 1.0 1.1 1.2] [--seeds 1]
"""

from __future__ import annotations

import argparse
import math
from collections import Counter

import numpy as np

from sonarnav.config import PRESETS
from sonarnav.evaluation.map_probes import door_world
from sonarnav.geometry import Pose
from sonarnav.planning import make_planner
from sonarnav.sim import run_episode

PLANNERS = ("vfh-star", "vfh-star-look")
MODELS = ("voting", "carving")
STARTS_X = (2.0, 3.0, 4.0, 5.0, 6.0)
GOAL = (4.0, 8.5)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--widths", type=float, nargs="+", default=[0.9, 1.0, 1.1, 1.2])
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--time-limit", type=float, default=90.0)
    args = parser.parse_args()
    print("| planner | grid.model | door (m) | reached | collision | trapped | timeout |"
          "\n|---|---|---|---|---|---|---|")
    for planner_name in PLANNERS:
        for model in MODELS:
            config = PRESETS["default"].with_overrides(
                [f"grid.model={model}", f"sim.time_limit_s={args.time_limit}"])
            for width in args.widths:
                world = door_world(width)
                outcomes: Counter[str] = Counter()
                for x in STARTS_X:
                    for seed in range(args.seeds):
                        planner = make_planner(planner_name, config)
                        episode = run_episode(world, planner, config,
                                              np.random.default_rng(seed),
                                              start=Pose(x, 2.0, math.pi / 2), goal=GOAL,
                                              record=False)
                        outcomes[episode.stats.outcome] += 1
                n = sum(outcomes.values())
                print(f"| `{planner_name}` | `{model}` | {width:.1f} | "
                      f"{outcomes['reached']}/{n} | {outcomes['collision']} | "
                      f"{outcomes['trapped']} | {outcomes['timeout']} |", flush=True)


if __name__ == "__main__":
    main()
