"""Sub-commands about the worlds themselves: ``worlds`` (list or draw) and ``survey``
(fly a world's fixed route and score the certainty map)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from sonarnav.cli.common import CliError, add_config_options, config_from_args
from sonarnav.evaluation.survey import survey
from sonarnav.world import list_worlds, load_world


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``worlds`` and ``survey`` on the ``sonarnav`` sub-parsers ``sub``."""
    worlds = sub.add_parser("worlds", help="list or draw the built-in worlds")
    worlds.add_argument("--json", action="store_true", help="print a JSON list")
    worlds.add_argument("--show", metavar="NAME", help="draw this world (name or map file)")
    worlds.add_argument("--out", metavar="F.png", help="where --show writes its figure")
    worlds.set_defaults(func=cmd_worlds)

    surv = sub.add_parser("survey", help="fly a world's fixed survey route, score the map",
                          description="Fly the world's survey route (blind waypoint "
                                      "following) and report the precision and recall of "
                                      "the certainty map against the truth.")
    surv.add_argument("--world", default="fig3-1", help="world with a 'route' (fig3-1)")
    surv.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    surv.add_argument("--seeds", type=int, default=5, help="number of flights (default 5)")
    surv.add_argument("--out", default="out", metavar="DIR", help="figure folder (./out)")
    surv.add_argument("--json", action="store_true", help="print one JSON object")
    add_config_options(surv)
    surv.set_defaults(func=cmd_survey)


def cmd_worlds(args: argparse.Namespace) -> int:
    if args.show:
        # lazy: sonarnav.plotting imports matplotlib, which `sonarnav --help` need not load
        from sonarnav.plotting import save_figure, world_figure

        world = load_world(args.show)
        out = Path(args.out or f"world_{world.name}.png")
        save_figure(world_figure(world), out)
        print(f"wrote {out}")
        return 0
    infos = list_worlds()
    if args.json:
        print(json.dumps([{
            "name": w.name, "kind": w.kind, "size_m": list(w.size_m),
            "start": None if w.start is None else [w.start.x, w.start.y, w.start.yaw],
            "goal": None if w.goal is None else list(w.goal)} for w in infos]))
        return 0
    print(f"{'name':<20} {'kind':<9} {'size (m)':<12} start (x, y, yaw°) -> goal (x, y)")
    for w in infos:
        size = f"{w.size_m[0]:.0f} x {w.size_m[1]:.0f}"
        route = ""
        if w.start is not None and w.goal is not None:
            route = (f"({w.start.x:.1f}, {w.start.y:.1f}, {math.degrees(w.start.yaw):.0f}) -> "
                     f"({w.goal[0]:.1f}, {w.goal[1]:.1f})")
        print(f"{w.name:<20} {w.kind:<9} {size:<12} {route}")
    return 0


def _finite(value: float) -> float | None:
    """``value``, or None where it is NaN (JSON has no NaN)."""
    return None if math.isnan(value) else value


def _nan(value: float | None) -> float:
    return math.nan if value is None else value


def cmd_survey(args: argparse.Namespace) -> int:
    # lazy: sonarnav.plotting imports matplotlib, which `sonarnav --help` need not load
    from sonarnav.plotting import flight_figure, save_figure

    if args.seeds < 1:
        raise CliError(f"--seeds must be at least 1, got {args.seeds}")
    config = config_from_args(args)
    world = load_world(args.world)
    rows = []
    for seed in range(args.seed, args.seed + args.seeds):
        episode, quality = survey(world, config, np.random.default_rng(seed))
        rows.append({"seed": seed, "outcome": episode.outcome,
                     "precision": _finite(round(quality.precision, 4)),
                     "recall": _finite(round(quality.recall, 4)),
                     "marked_cells": quality.n_marked,
                     "boundary_cells": quality.n_boundary})
        if seed == args.seed:
            figure = save_figure(flight_figure(episode, config, planner_name="survey route"),
                                 Path(args.out) / f"survey_{world.name}.png")
    precision = _finite(float(np.nanmean([_nan(r["precision"]) for r in rows])))
    recall = _finite(float(np.nanmean([_nan(r["recall"]) for r in rows])))
    if args.json:
        print(json.dumps({"world": world.name, "runs": rows, "precision_mean": precision,
                          "recall_mean": recall, "figure": str(figure)}))
        return 0
    for r in rows:
        print(f"seed {r['seed']}: {r['outcome']}, precision {_nan(r['precision']):.3f}, "
              f"recall {_nan(r['recall']):.3f} ({r['marked_cells']} cells marked, "
              f"{r['boundary_cells']} boundary cells within 3 m of the path)")
    print(f"mean over {len(rows)} flights: precision {_nan(precision):.3f}, "
          f"recall {_nan(recall):.3f}")
    print(f"wrote {figure}")
    return 0
