"""Sub-commands that fly single episodes: ``fly`` (with ``--inspect``) and ``compare``."""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from sonarnav.cli.common import (
    CliError,
    add_config_options,
    add_task_options,
    config_from_args,
    start_goal,
)
from sonarnav.cli.paths import output_file, output_folder
from sonarnav.config import Config
from sonarnav.geometry import Pose
from sonarnav.planning import Planner, make_planner
from sonarnav.recording.mcap_recorder import McapRecorder
from sonarnav.sim import Episode, Recorder, run_episode
from sonarnav.sim.tum import save_trajectories
from sonarnav.world import World, load_world


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``fly`` and ``compare`` on the ``sonarnav`` sub-parsers ``sub``."""
    fly = sub.add_parser("fly", help="fly one episode and draw it",
                         description="Fly one episode in a world and write a figure of the "
                                     "flight beside the certainty map it built.")
    fly.add_argument("--world", default="fig3-1",
                     help="built-in world name (see `sonarnav worlds`) or a map file: ROS "
                          "map YAML, world YAML or ASCII .txt (default: fig3-1)")
    fly.add_argument("--planner", default="vfh-star",
                     help="a planner of `sonarnav planners` (default vfh-star)")
    add_task_options(fly)
    fly.add_argument("--out", default="out", metavar="DIR",
                     help="folder for the figures (default ./out)")
    fly.add_argument("--inspect", type=int, metavar="STEP",
                     help="also draw the planner's intermediates at decision STEP")
    fly.add_argument("--save-map", action="store_true",
                     help="also write the certainty map: a PNG (black occupied, white "
                          "free, grey unexplored) and a raw-mode ROS map with exact counts")
    fly.add_argument("--tum", action="store_true",
                     help="also write the true and the estimated trajectory in the TUM "
                          "format (trajectory_WORLD_PLANNER_truth.tum, …_estimate.tum: "
                          "`evo_ape tum` reads them)")
    fly.add_argument("--record", metavar="FILE.mcap",
                     help="also write the flight as an MCAP recording (simulated time) to "
                          "open in Foxglove (needs sonarnav[record])")
    fly.add_argument("--animate", metavar="FILE.gif|FILE.mp4",
                     help="also write an animation of the flight: beams, the certainty map "
                          "filling in and the polar histogram (MP4 needs sonarnav[video])")
    fly.add_argument("--json", action="store_true", help="print one JSON object")
    add_config_options(fly)
    fly.set_defaults(func=cmd_fly)

    compare = sub.add_parser("compare", help="fly several planners on one task, side by side",
                             description="Fly each planner from the same start to the same "
                                         "goal with the same noise seed; draw the paths "
                                         "side by side.")
    compare.add_argument("--world", default="long-wall", help="world name or map file")
    compare.add_argument("--planners", nargs="+", default=["vfh", "vfh-star"],
                         metavar="NAME", help="planners to compare (default: vfh vfh-star)")
    add_task_options(compare)
    compare.add_argument("--out", default="out", metavar="DIR", help="figure folder (./out)")
    compare.add_argument("--json", action="store_true", help="print one JSON object")
    add_config_options(compare)
    compare.set_defaults(func=cmd_compare)


def cmd_fly(args: argparse.Namespace) -> int:
    if args.inspect is not None and args.inspect < 0:
        raise CliError(f"--inspect takes a decision number >= 0, got {args.inspect}")
    out = output_folder(args.out, "--out")
    if args.record is not None:
        output_file(args.record, "--record", (".mcap",))
    if args.animate is not None:
        output_file(args.animate, "--animate", (".gif", ".mp4"))
    config = config_from_args(args)
    world = load_world(args.world)
    planner = make_planner(args.planner, config)
    start, goal = start_goal(args, world)
    recorders: list[Recorder] = []
    if args.record is not None:
        recorders.append(McapRecorder(args.record, world, goal, config,
                                      metadata={"planner": planner.name,
                                                "seed": str(args.seed)}))
    if args.animate is not None:
        # lazy: sonarnav.plotting imports matplotlib, which `sonarnav --help` need not load
        from sonarnav.plotting.animation import FlightAnimator

        recorders.append(FlightAnimator(args.animate, world, goal, config,
                                        planner_name=planner.name, progress=not args.json))
    episode = _fly_with_progress(world, planner, config, start, goal, seed=args.seed,
                                 quiet=args.json, recorders=recorders)

    # lazy: sonarnav.plotting imports matplotlib, which `sonarnav --help` need not load
    from sonarnav.plotting import flight_figure, save_figure

    figure = out / f"flight_{world.name}_{planner.name}.png"
    save_figure(flight_figure(episode, config, planner_name=planner.name), figure)
    written = [figure, *(Path(p) for p in (args.record, args.animate) if p is not None)]
    if args.save_map:
        stem = out / f"map_{world.name}_{planner.name}"
        written += [episode.grid.save_png(stem.with_suffix(".png")),
                    episode.grid.save_ros_map(stem.with_suffix(".yaml"))]
    if args.tum:
        written += save_trajectories(episode.trace, out / f"trajectory_{world.name}_"
                                                          f"{planner.name}")
    if args.inspect is not None:
        written += _inspect(episode, args.inspect, out, world.name, planner.name)
    _report(args, episode, world.name, planner.name, config, written)
    return 0


def _report(args: argparse.Namespace, episode: Episode, world: str, planner: str,
            config: Config, written: Sequence[Path]) -> None:
    """Print the flight's outcome: one JSON object with ``--json``, else a few lines."""
    if args.json:
        print(json.dumps({
            "world": world, "planner": planner, "seed": args.seed,
            "outcome": episode.outcome, "reached": episode.reached,
            "collided": episode.collided, "time_s": round(episode.time_s, 3),
            "path_length_m": round(episode.path_length_m, 3), "steps": episode.steps,
            "min_clearance_m": round(episode.min_clearance_m, 3),
            "pose_error": episode.pose_error.summary(),
            "figures": [str(p) for p in written],
        }))
    else:
        print(f"{world} · {planner} · seed {args.seed}: {episode.outcome} after "
              f"{episode.time_s:.1f} s, path {episode.path_length_m:.1f} m, "
              f"{episode.steps} decisions, closest {episode.min_clearance_m:.2f} m from the "
              "body's edge to an obstacle")
        if config.localization.method != "truth":
            e = episode.pose_error
            print(f"pose error ({config.localization.method}): {e.ate_rmse_m:.2f} m RMS, "
                  f"{e.final_m:.2f} m at the end, {e.max_m:.2f} m at most")
        for path in written:
            print(f"wrote {path}")


def _fly_with_progress(world: World, planner: Planner, config: Config, start: Pose,
                       goal: tuple[float, float], *, seed: int, quiet: bool,
                       recorders: Sequence[Recorder] = ()) -> Episode:
    """Fly one recorded episode with a progress bar in simulated seconds, telling
    ``recorders`` as well."""
    # lazy: tqdm is needed only once a flight starts, not for `sonarnav --help`
    from tqdm import tqdm

    limit = config.sim.time_limit_s
    # shown only on a terminal (disable=None) and only for flights longer than 2 s
    with tqdm(total=round(limit, 1), unit="sim s", delay=2.0, leave=False,
              disable=True if quiet else None,
              desc=f"{world.name} · {planner.name}") as bar:
        def progress(t_s: float) -> None:
            bar.update(round(t_s, 1) - bar.n)

        return run_episode(world, planner, config, np.random.default_rng(seed),
                           start=start, goal=goal, record=True, progress=progress,
                           recorders=recorders)


def _inspect(episode: Episode, step: int, out: Path, world_name: str,
             planner_name: str) -> list[Path]:
    """Draw the planner's intermediates at decision ``step``; returns the figure path."""
    # lazy: sonarnav.plotting imports matplotlib, which `sonarnav --help` need not load
    from sonarnav.plotting import inspect_episode

    if episode.trace is None:  # run_episode records a trace when asked to (record=True)
        raise RuntimeError("the flight was not recorded, nothing to inspect")
    decisions = episode.trace.decisions
    if not 0 <= step < len(decisions):
        raise CliError(f"--inspect {step}: the flight made {len(decisions)} decisions, "
                       f"choose a step in 0..{len(decisions) - 1}")
    path = out / f"inspect_{world_name}_{planner_name}_step{step}.png"
    return [inspect_episode(episode, step, path, planner_name=planner_name)]


def cmd_compare(args: argparse.Namespace) -> int:
    # lazy: sonarnav.plotting imports matplotlib, which `sonarnav --help` need not load
    from sonarnav.plotting import comparison_figure, save_figure

    out = output_folder(args.out, "--out")
    config = config_from_args(args)
    world = load_world(args.world)
    planners = [make_planner(name, config) for name in args.planners]
    start, goal = start_goal(args, world)
    episodes = [run_episode(world, planner, config, np.random.default_rng(args.seed),
                            start=start, goal=goal, record=True) for planner in planners]
    names = [p.name for p in planners]
    path = out / f"compare_{world.name}_{'_'.join(names)}.png"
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
