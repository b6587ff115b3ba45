"""Measure the certainty grid's inverse sensor models (``grid.model``) against each other.

For each model: the survey of ``fig3-1`` (precision and recall, 5 % spurious returns,
seeds 0–4, as ``sonarnav survey --set sonar.p_spurious=0.05 --set grid.model=MODEL``), how
often a door of 0.9–1.2 m stays open in the map (``evaluation.map_probes``: seven fixed
routes × three seeds per width; open = a free run between the jambs of at least
2·(r_quadrotor + r_buffer) = 0.84 m, the width VFH+'s enlargement needs, and of at
least the vehicle's 0.54 m), and the mapped size of a 0.1 m post circled at 1.5 m
(three seeds). Prints markdown tables.

    python docs/scripts/measure_maps.py [--models voting carving] [--seeds 3] [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse

import numpy as np

from sonarnav.config import GRID_MODELS, PRESETS
from sonarnav.evaluation.map_probes import door_trials, post_trials
from sonarnav.evaluation.survey import survey
from sonarnav.world import load_world

WIDTHS_M = (0.9, 1.0, 1.1, 1.2)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--models", nargs="+", default=list(GRID_MODELS))
    parser.add_argument("--seeds", type=int, default=3, help="seeds per door route / post")
    parser.add_argument("--survey-seeds", type=int, default=5)
    parser.add_argument("--set", nargs="+", default=[], metavar="GROUP.KEY=VALUE",
                        help="overrides for every run, e.g. grid.carve_ratio=4")
    args = parser.parse_args()
    seeds = tuple(range(args.seeds))
    base = PRESETS["default"].with_overrides(args.set)
    need = 2 * (base.vehicle.radius_m + base.planner.r_buffer_m)
    width = 2 * base.vehicle.radius_m
    print("| model | survey precision | survey recall |\n|---|---|---|")
    world = load_world("fig3-1")
    for model in args.models:
        config = base.with_overrides([f"grid.model={model}", "sonar.p_spurious=0.05"])
        scores = [survey(world, config, np.random.default_rng(seed))[1]
                  for seed in range(args.survey_seeds)]
        print(f"| `{model}` | {np.mean([q.precision for q in scores]):.3f} | "
              f"{np.mean([q.recall for q in scores]):.3f} |")
    print(f"\n| model | door (m) | open ≥ {need:.2f} m | open ≥ {width:.2f} m | "
          "mean gap (m) |\n|---|---|---|---|---|")
    for model in args.models:
        config = base.with_overrides([f"grid.model={model}"])
        for w in WIDTHS_M:
            gaps = np.array([t.gap_m for t in door_trials(w, config, seeds)])
            print(f"| `{model}` | {w:.1f} | {np.sum(gaps >= need - 1e-9)}/{len(gaps)} | "
                  f"{np.sum(gaps >= width - 1e-9)}/{len(gaps)} | {gaps.mean():.2f} |")
    print("\n| model | post found | occupied cells | mapped extent (m), true 0.10 |\n"
          "|---|---|---|---|")
    for model in args.models:
        config = base.with_overrides([f"grid.model={model}"])
        sizes = post_trials(config, seeds)
        print(f"| `{model}` | {sum(s.found for s in sizes)}/{len(sizes)} | "
              f"{np.mean([s.cells for s in sizes]):.1f} | "
              f"{np.mean([s.extent_m for s in sizes]):.2f} |")


if __name__ == "__main__":
    main()
