"""What the ``sonarnav`` sub-commands share: the usage error and its exit status, the
option groups several commands take, and turning those options into a ``Config`` and a
start/goal pair.

This module imports no other ``sonarnav.cli`` module; every command module imports it.
"""

from __future__ import annotations

import argparse
import dataclasses
import math

from sonarnav.config import PRESETS, Config, SimConfig, preset
from sonarnav.geometry import Pose
from sonarnav.world import World

EXIT_USAGE = 2


class CliError(ValueError):
    """A command-line argument that is not accepted."""


def config_from_args(args: argparse.Namespace, preset_name: str | None = None) -> Config:
    """The ``Config`` of ``--preset`` (or ``preset_name``), then ``--config``, ``--set``,
    ``--goal-tolerance`` and ``--time-limit`` over it."""
    base = preset(preset_name or args.preset or "default")
    config = Config.load(args.config, base) if args.config else base
    if args.set:
        config = config.with_overrides(args.set)
    changes = {}
    if args.goal_tolerance is not None:
        changes["goal_tolerance_m"] = args.goal_tolerance
    if args.time_limit is not None:
        changes["time_limit_s"] = args.time_limit
    if changes:
        values = dataclasses.asdict(config.sim) | changes
        config = config.replace(sim=SimConfig(**values))
    return config


def add_config_options(parser: argparse.ArgumentParser) -> None:
    """The "parameters" group read by ``config_from_args``."""
    group = parser.add_argument_group("parameters")
    group.add_argument("--preset", metavar="NAME",
                       help=f"parameter set to start from: {', '.join(PRESETS)} (default: "
                            "default, the thesis's parameters with this project's additions; "
                            "thesis-literal turns every addition off)")
    group.add_argument("--config", metavar="FILE", help="YAML file of parameter groups "
                       "(vehicle, sonar, grid, planner, sim) applied over the preset")
    group.add_argument("--set", metavar="GROUP.KEY=VALUE", nargs="+", action="extend",
                       help="override parameters, e.g. --set planner.mu1=6 sonar.p_miss=0")
    group.add_argument("--goal-tolerance", type=float, metavar="M",
                       help="distance to the goal that counts as reached (m)")
    group.add_argument("--time-limit", type=float, metavar="S",
                       help="episode time limit (s)")


def add_task_options(parser: argparse.ArgumentParser) -> None:
    """``--start``, ``--goal`` (read by ``start_goal``) and ``--seed``."""
    parser.add_argument("--start", nargs=3, type=float, metavar=("X", "Y", "YAW"),
                        help="start pose: metres, metres, degrees (default: the world's)")
    parser.add_argument("--goal", nargs=2, type=float, metavar=("X", "Y"),
                        help="goal position in metres (default: the world's)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")


def add_executor_options(parser: argparse.ArgumentParser) -> None:
    """The "executor" group: ``--workers`` and ``--dask``."""
    group = parser.add_argument_group("executor")
    group.add_argument("--workers", type=int, metavar="N",
                       help="local worker processes, or LocalCluster workers with --dask "
                            "local (default: every core); 1 = serial in this process")
    group.add_argument("--dask", metavar="ADDRESS",
                       help="run on a Dask cluster: tcp://HOST:PORT of a scheduler, or "
                            "'local' for a LocalCluster (needs sonarnav[dask])")


def start_goal(args: argparse.Namespace, world: World) -> tuple[Pose, tuple[float, float]]:
    """The start pose and goal of ``--start``/``--goal``, defaulting to the world's."""
    start = world.start
    if args.start is not None:
        x, y, yaw_deg = args.start
        start = Pose(x, y, math.radians(yaw_deg))
    goal = world.goal
    if args.goal is not None:
        goal_x, goal_y = args.goal
        goal = (goal_x, goal_y)
    if start is None or goal is None:
        raise CliError(f"world {world.name!r} has no built-in start and goal: give --start "
                       "X Y YAW and --goal X Y")
    return start, goal
