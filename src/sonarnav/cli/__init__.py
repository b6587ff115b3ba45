"""The ``sonarnav`` command line (also ``python -m sonarnav``).

Every sub-command turns bad input into one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

EXIT_USAGE = 2


class CliError(ValueError):
    """A command-line argument that is not accepted."""


def config_from_args(args):
    """The ``Config`` of ``--config``, ``--set``, ``--goal-tolerance`` and ``--time-limit``."""
    from sonarnav.config import Config, SimConfig

    config = Config.load(args.config) if args.config else Config()
    if args.set:
        config = config.with_overrides(args.set)
    sim = config.sim
    changes = {}
    if args.goal_tolerance is not None:
        changes["goal_tolerance_m"] = args.goal_tolerance
    if args.time_limit is not None:
        changes["time_limit_s"] = args.time_limit
    if changes:
        import dataclasses

        values = dataclasses.asdict(sim) | changes
        config = config.replace(sim=SimConfig(**values))
    return config


def _add_config_options(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("parameters")
    group.add_argument("--config", metavar="FILE", help="YAML file of parameter groups "
                       "(vehicle, sonar, grid, planner, sim); defaults: the thesis preset")
    group.add_argument("--set", metavar="GROUP.KEY=VALUE", nargs="+", action="extend",
                       help="override parameters, e.g. --set planner.mu1=6 sonar.p_miss=0")
    group.add_argument("--goal-tolerance", type=float, metavar="M",
                       help="distance to the goal that counts as reached (m)")
    group.add_argument("--time-limit", type=float, metavar="S",
                       help="episode time limit (s)")


def _add_task_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--start", nargs=3, type=float, metavar=("X", "Y", "YAW"),
                        help="start pose: metres, metres, degrees (default: the world's)")
    parser.add_argument("--goal", nargs=2, type=float, metavar=("X", "Y"),
                        help="goal position in metres (default: the world's)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")


def _start_goal(args, world):
    from sonarnav.geometry import Pose

    start = world.start
    if args.start is not None:
        x, y, yaw_deg = args.start
        start = Pose(x, y, math.radians(yaw_deg))
    goal = tuple(args.goal) if args.goal is not None else world.goal
    if start is None or goal is None:
        raise CliError(f"world {world.name!r} has no built-in start and goal: give --start "
                       "X Y YAW and --goal X Y")
    return start, goal


def cmd_fly(args) -> int:
    import numpy as np

    from sonarnav.planning import make_planner
    from sonarnav.sim import run_episode
    from sonarnav.world import load_world

    if args.inspect is not None and args.inspect < 0:
        raise CliError(f"--inspect takes a decision number >= 0, got {args.inspect}")
    config = config_from_args(args)
    world = load_world(args.world)
    planner = make_planner(args.planner, config)
    start, goal = _start_goal(args, world)
    out = Path(args.out)

    from tqdm import tqdm

    limit = config.sim.time_limit_s
    # shown only on a terminal (disable=None) and only for flights longer than 2 s
    with tqdm(total=round(limit, 1), unit="sim s", delay=2.0, leave=False,
              disable=True if args.json else None,
              desc=f"{world.name} · {planner.name}") as bar:
        def progress(t_s: float) -> None:
            bar.update(round(t_s, 1) - bar.n)

        episode = run_episode(world, planner, config, np.random.default_rng(args.seed),
                              start=start, goal=goal, record=True, progress=progress)

    from sonarnav.plotting import flight_figure, save_figure

    figure = out / f"flight_{world.name}_{planner.name}.png"
    save_figure(flight_figure(episode, config, planner_name=planner.name), figure)
    written = [figure]
    if args.save_map:
        stem = out / f"map_{world.name}_{planner.name}"
        written += [episode.grid.save_png(stem.with_suffix(".png")),
                    episode.grid.save_ros_map(stem.with_suffix(".yaml"))]
    if args.inspect is not None:
        written += _inspect(episode, args.inspect, out, world.name, planner.name)
    if args.json:
        print(json.dumps({
            "world": world.name, "planner": planner.name, "seed": args.seed,
            "outcome": episode.outcome, "reached": episode.reached,
            "collided": episode.collided, "time_s": round(episode.time_s, 3),
            "path_length_m": round(episode.path_length_m, 3), "steps": episode.steps,
            "figures": [str(p) for p in written],
        }))
    else:
        print(f"{world.name} · {planner.name} · seed {args.seed}: {episode.outcome} after "
              f"{episode.time_s:.1f} s, path {episode.path_length_m:.1f} m, "
              f"{episode.steps} decisions, min clearance {episode.min_clearance_m:.2f} m")
        for path in written:
            print(f"wrote {path}")
    return 0


def cmd_compare(args) -> int:
    import numpy as np

    from sonarnav.planning import make_planner
    from sonarnav.plotting import comparison_figure, save_figure
    from sonarnav.sim import run_episode
    from sonarnav.world import load_world

    config = config_from_args(args)
    world = load_world(args.world)
    planners = [make_planner(name, config) for name in args.planners]
    start, goal = _start_goal(args, world)
    episodes = [run_episode(world, planner, config, np.random.default_rng(args.seed),
                            start=start, goal=goal, record=True) for planner in planners]
    names = [p.name for p in planners]
    path = Path(args.out) / f"compare_{world.name}_{'_'.join(names)}.png"
    save_figure(comparison_figure(episodes, config, names), path)
    results = [{"planner": name, **ep.summary()} for name, ep in zip(names, episodes,
                                                                      strict=True)]
    if args.json:
        print(json.dumps({"world": world.name, "seed": args.seed, "episodes": results,
                          "figure": str(path)}))
        return 0
    for r in results:
        print(f"{world.name} · {r['planner']} · seed {args.seed}: {r['outcome']} after "
              f"{r['time_s']:.1f} s, path {r['path_length_m']:.1f} m")
    print(f"wrote {path}")
    return 0


def _inspect(episode, step: int, out: Path, world_name: str, planner_name: str):
    from sonarnav.plotting import inspect_episode

    decisions = episode.trace.decisions
    if not 0 <= step < len(decisions):
        raise CliError(f"--inspect {step}: the flight made {len(decisions)} decisions, "
                       f"choose a step in 0..{len(decisions) - 1}")
    path = out / f"inspect_{world_name}_{planner_name}_step{step}.png"
    return [inspect_episode(episode, step, path, planner_name=planner_name)]


def cmd_worlds(args) -> int:
    from sonarnav.world import list_worlds, load_world

    if args.show:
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


def cmd_survey(args) -> int:
    import numpy as np

    from sonarnav.evaluation.survey import survey
    from sonarnav.plotting import flight_figure, save_figure
    from sonarnav.world import load_world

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


def cmd_bench(args) -> int:
    from tqdm import tqdm

    from sonarnav.evaluation.bench import format_report, run_benchmarks

    if args.repeat < 1:
        raise CliError(f"--repeat must be at least 1, got {args.repeat}")
    with tqdm(desc="bench", disable=True if args.json else None, leave=False,
              bar_format="{desc} {elapsed}") as bar:
        report = run_benchmarks(args.repeat, config_from_args(args),
                                progress=lambda name: bar.set_description(f"bench: {name}"))
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report, indent=2) if args.json else format_report(report))
    return 0


def build_parser() -> argparse.ArgumentParser:
    from sonarnav import __version__

    parser = argparse.ArgumentParser(
        prog="sonarnav",
        description="Sonar certainty-grid mapping and VFH-family navigation for a "
                    "quadrotor: fly, inspect and evaluate.")
    parser.add_argument("--version", action="version", version=f"sonarnav {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    fly = sub.add_parser("fly", help="fly one episode and draw it",
                         description="Fly one episode in a world and write a figure of the "
                                     "flight beside the certainty map it built.")
    fly.add_argument("--world", default="fig3-1",
                     help="built-in world name (see `sonarnav worlds`) or a map file: ROS "
                          "map YAML, world YAML or ASCII .txt (default: fig3-1)")
    fly.add_argument("--planner", default="vfh-star",
                     help="vff, vfh, vfh-plus or vfh-star (aliases vfh+, vfh*); "
                          "default vfh-star")
    _add_task_options(fly)
    fly.add_argument("--out", default="out", metavar="DIR",
                     help="folder for the figures (default ./out)")
    fly.add_argument("--inspect", type=int, metavar="STEP",
                     help="also draw the planner's intermediates at decision STEP")
    fly.add_argument("--save-map", action="store_true",
                     help="also write the certainty map: a PNG (black occupied, white "
                          "free, grey unexplored) and a raw-mode ROS map with exact counts")
    fly.add_argument("--json", action="store_true", help="print one JSON object")
    _add_config_options(fly)
    fly.set_defaults(func=cmd_fly)

    compare = sub.add_parser("compare", help="fly several planners on one task, side by side",
                             description="Fly each planner from the same start to the same "
                                         "goal with the same noise seed; draw the paths "
                                         "side by side.")
    compare.add_argument("--world", default="long-wall", help="world name or map file")
    compare.add_argument("--planners", nargs="+", default=["vfh", "vfh-star"],
                         metavar="NAME", help="planners to compare (default: vfh vfh-star)")
    _add_task_options(compare)
    compare.add_argument("--out", default="out", metavar="DIR", help="figure folder (./out)")
    compare.add_argument("--json", action="store_true", help="print one JSON object")
    _add_config_options(compare)
    compare.set_defaults(func=cmd_compare)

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
    _add_config_options(surv)
    surv.set_defaults(func=cmd_survey)

    bench = sub.add_parser("bench", help="time the kernels, planners and episodes",
                           description="Median timings of sensing, each planner's decision "
                                       "and whole episodes, with ratios to the thesis.")
    bench.add_argument("--repeat", type=int, default=20, help="repeats per timing (20)")
    bench.add_argument("--json", action="store_true", help="print JSON")
    bench.add_argument("--out", metavar="FILE", help="also write the JSON to FILE")
    _add_config_options(bench)
    bench.set_defaults(func=cmd_bench)

    from sonarnav.cli import montecarlo as cli_montecarlo

    cli_montecarlo.add_commands(sub, _add_config_options)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("sonarnav: interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError) as exc:
        message = str(exc) if isinstance(exc, ValueError) else f"{exc.filename}: {exc.strerror}"
        print(f"sonarnav: error: {message}", file=sys.stderr)
        return EXIT_USAGE
