"""Sub-commands about the worlds themselves: ``worlds`` (list or draw), ``worlds generate``
(indoor worlds and their tasks) and ``survey`` (fly a world's fixed route and score the
certainty map)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from sonarnav.cli.common import CliError, add_config_options, config_from_args
from sonarnav.cli.paths import output_file, output_folder
from sonarnav.evaluation.indoor import (
    MIN_DETOUR,
    SuiteWorld,
    generate_suite,
    write_suite_tasks,
    write_suite_world,
)
from sonarnav.evaluation.survey import survey
from sonarnav.world import list_worlds, load_world
from sonarnav.world.generate import FAMILIES

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")   # what matplotlib writes by the name
# a suite of 3 families × MAX_WORLDS worlds: about 25 minutes and 150 MB on a laptop core
MAX_WORLDS = 500
MAX_TASKS_PER_WORLD = 100

SHEET_WORLDS_PER_FAMILY = 4     # worlds of each family on the contact sheet


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``worlds`` and ``survey`` on the ``sonarnav`` sub-parsers ``sub``."""
    worlds = sub.add_parser("worlds", help="list or draw the built-in worlds")
    worlds.add_argument("--json", action="store_true", help="print a JSON list")
    worlds.add_argument("--show", metavar="NAME", help="draw this world (name or map file)")
    worlds.add_argument("--out", metavar="F.png", help="where --show writes its figure")
    worlds.set_defaults(func=cmd_worlds)
    _add_generate(worlds.add_subparsers(
        dest="worlds_command", metavar="[generate]",
        title="sub-command (optional; without it: list or draw the built-in worlds)"))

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


def _add_generate(sub: argparse._SubParsersAction) -> None:
    gen = sub.add_parser(
        "generate", help="generate indoor worlds (ROS maps) and a tasks CSV",
        description="Draw offices (rooms off corridors, doors 0.9-1.5 m, dead-end rooms, "
                    "furniture), corridor networks (turns, T-junctions, dead ends, side "
                    "rooms) or clutter halls (posts, chair and table legs, boxes) from a "
                    "seed; write each as a trinary ROS map (0.05 m) into DIR with "
                    "DIR/tasks.csv of start/goal pairs the vehicle can reach, a share of "
                    "them with a detour, and a contact sheet DIR/worlds.png. Run them with "
                    "`sonarnav montecarlo --tasks DIR/tasks.csv`.")
    gen.add_argument("--family", nargs="+", required=True, metavar="NAME",
                     help=f"world families: {', '.join(FAMILIES)}")
    gen.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    gen.add_argument("--out", required=True, metavar="DIR",
                     help="output folder (must not hold a tasks.csv yet)")
    gen.add_argument("--count", type=int, default=1, metavar="K",
                     help=f"worlds per family, at most {MAX_WORLDS} (each takes about 1 s and "
                          f"100 kB; default 1)")
    gen.add_argument("--tasks-per-world", type=int, default=5, metavar="N",
                     help=f"tasks per world, at most {MAX_TASKS_PER_WORLD} (default 5)")
    gen.add_argument("--detour-share", type=float, default=0.5, metavar="F",
                     help=f"share of the tasks whose shortest path is at least {MIN_DETOUR} "
                          "times the straight line (default 0.5)")
    gen.add_argument("--no-sheet", action="store_true",
                     help="do not draw the contact sheet DIR/worlds.png")
    gen.add_argument("--json", action="store_true", help="print one JSON object")
    add_config_options(gen)
    gen.set_defaults(func=cmd_generate)


def cmd_generate(args: argparse.Namespace) -> int:
    out = output_folder(args.out, "--out")
    if (out / "tasks.csv").exists():
        raise CliError(f"--out {out} already holds a tasks.csv; choose another folder or "
                       "remove it")
    for option, value, most in (("--count", args.count, MAX_WORLDS),
                                ("--tasks-per-world", args.tasks_per_world,
                                 MAX_TASKS_PER_WORLD)):
        if not 1 <= value <= most:
            raise CliError(f"{option} must be in [1, {most}], got {value}")
    if not 0.0 <= args.detour_share <= 1.0:
        raise CliError(f"--detour-share must be in [0, 1], got {args.detour_share}")
    unknown = [f for f in args.family if f not in FAMILIES]
    if unknown:
        raise CliError(f"--family {unknown[0]!r} is not a world family "
                       f"(accepted: {', '.join(FAMILIES)})")
    if args.seed < 0:
        raise CliError(f"--seed must be >= 0, got {args.seed}")
    config = config_from_args(args)
    # lazy: tqdm is needed only once worlds are drawn, not for `sonarnav --help`
    from tqdm import tqdm

    items: list[SuiteWorld] = []
    suite = generate_suite(list(dict.fromkeys(args.family)), args.seed, args.count, config,
                           tasks_per_world=args.tasks_per_world,
                           detour_share=args.detour_share)
    with tqdm(suite, total=args.count * len(set(args.family)), unit="world",
              disable=True if args.json else None, leave=False) as bar:
        for item in bar:
            write_suite_world(out, item)
            items.append(item)
    tasks_csv = write_suite_tasks(out / "tasks.csv", items)
    sheet = None
    if not args.no_sheet:
        # lazy: sonarnav.plotting imports matplotlib, which `sonarnav --help` need not load
        from sonarnav.plotting import save_figure, suite_figure

        shown = [(i.world, i.tasks) for i in items if i.index < SHEET_WORLDS_PER_FAMILY]
        sheet = save_figure(suite_figure(shown, min_detour=MIN_DETOUR), out / "worlds.png")
    tasks = [t for i in items for t in i.tasks]
    families = {f: sum(i.family == f for i in items) for f in dict.fromkeys(args.family)}
    summary = {
        "out": str(out), "tasks_csv": str(tasks_csv), "sheet": None if sheet is None
        else str(sheet), "worlds": len(items), "tasks": len(tasks),
        "detour_tasks": sum(t.extra["detour"] >= MIN_DETOUR for t in tasks),
        "away_tasks": sum(t.extra["away_m"] > 0 for t in tasks),
        "families": families}
    if args.json:
        print(json.dumps(summary))
        return 0
    counts = ", ".join(f"{n} {f}" for f, n in families.items())
    print(f"wrote {len(items)} worlds ({counts}) and {len(tasks)} tasks to {out}: "
          f"{summary['detour_tasks']} with shortest path >= "
          f"{MIN_DETOUR} x the straight line, {summary['away_tasks']} that first move away "
          "from the goal")
    print(f"run them: sonarnav montecarlo --tasks {tasks_csv} --planners vfh-star")
    if sheet is not None:
        print(f"wrote {sheet}")
    return 0


def cmd_worlds(args: argparse.Namespace) -> int:
    if args.show:
        # lazy: sonarnav.plotting imports matplotlib, which `sonarnav --help` need not load
        from sonarnav.plotting import save_figure, world_figure

        if args.out is not None:
            output_file(args.out, "--out", FIGURE_SUFFIXES)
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
    out = output_folder(args.out, "--out")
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
                                 out / f"survey_{world.name}.png")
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
