"""What the ``sonarnav`` sub-commands share: the usage error and its exit status, the
option groups several commands take, and turning those options into a ``Config`` and a
start/goal pair.

This module imports no other ``sonarnav.cli`` module; every command module imports it.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
from pathlib import Path
from typing import NoReturn

from sonarnav.config import PRESETS, Config, SimConfig, describe, groups, preset
from sonarnav.geometry import Pose
from sonarnav.world import World

EXIT_USAGE = 2


MAX_SEED = 2**63 - 1     # seeds are stored as signed 64-bit integers
MAX_WORKERS = 256
CONFIG_FORMATS = ("yaml", "toml")


class CliError(ValueError):
    """A command-line argument that is not accepted."""


class OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line on stderr (exit status 2),
    naming the command and pointing to its ``--help``."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"sonarnav: error: {' '.join(message.split())} "
                              f"(see {self.prog} --help)\n")


def seed_value(text: str) -> int:
    """``--seed``: an integer in [0, 2**63 - 1]."""
    return bounded_int(text, 0, MAX_SEED)


def bounded_int(text: str, lo: int, hi: int) -> int:
    """An argparse ``type``: the integer ``text`` if within [lo, hi]."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if not lo <= value <= hi:
        raise argparse.ArgumentTypeError(f"{value} is outside [{lo}, {hi}]")
    return value


def workers_value(text: str) -> int:
    """``--workers``: an integer in [1, MAX_WORKERS]."""
    return bounded_int(text, 1, MAX_WORKERS)


def format_config(config: Config, fmt: str = "yaml") -> str:
    """Every parameter of ``config`` as a YAML or TOML file that ``--config`` reads back:
    one section per group (``sonarnav.config.groups``, the registered ones included), one
    line per key, its value and a comment with its unit, range and meaning."""
    if fmt not in CONFIG_FORMATS:
        raise CliError(f"--format must be one of {', '.join(CONFIG_FORMATS)}, got {fmt!r}")
    lines = []
    for group, cls in groups().items():
        values = config.group(cls)
        lines.append(f"[{group}]" if fmt == "toml" else f"{group}:")
        for f in dataclasses.fields(values):
            value = getattr(values, f.name)
            text = (str(value).lower() if isinstance(value, bool)
                    else json.dumps(value) if isinstance(value, str) else repr(value))
            about = describe(f)
            unit = f"{about['unit']}; " if about["unit"] else ""
            key = f"{f.name} = {text}" if fmt == "toml" else f"  {f.name}: {text}"
            lines.append(f"{key:<34} # {unit}{about['range']}; {about['meaning']}")
        lines.append("")
    return "\n".join(lines)


def write_config(config: Config, path: str | Path) -> Path:
    """Write ``config`` to ``path`` as TOML (suffix ``.toml``) or YAML; returns the path,
    or writes to stdout for ``-``."""
    path = Path(path)
    text = format_config(config, "toml" if path.suffix.lower() == ".toml" else "yaml")
    if str(path) == "-":
        sys.stdout.write(text)
        return path
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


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
    group.add_argument("--config", metavar="FILE", help="YAML or TOML (.toml) file of "
                       f"parameter groups ({', '.join(groups())}) applied over the preset; "
                       "`sonarnav config show` writes one")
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
    parser.add_argument("--seed", type=seed_value, default=0,
                        help="random seed in [0, 2**63 - 1] (default 0)")


def add_executor_options(parser: argparse.ArgumentParser) -> None:
    """The "executor" group: ``--workers`` and ``--dask``."""
    group = parser.add_argument_group("executor")
    group.add_argument("--workers", type=workers_value, metavar="N",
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
