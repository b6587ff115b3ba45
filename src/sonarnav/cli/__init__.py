"""The ``sonarnav`` command line (also ``python -m sonarnav``).

Each command group lives in its own module (``flight``: fly, compare; ``worlds``: worlds,
survey; ``planners``; ``bench``; ``montecarlo``: montecarlo, report, reproduce; ``config``:
config show; ``mavlink``: sim --mavlink, companion), which registers its
sub-parsers through ``add_commands``; what they share is in ``common`` and ``paths``
(output paths checked before any work). Imports run one way: this package imports the
command modules, and they import only ``common`` and ``paths``.

Every sub-command turns bad input into one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import os
import sys

from sonarnav import __version__
from sonarnav.cli import bench, config, flight, mavlink, montecarlo, planners, worlds
from sonarnav.cli.common import EXIT_USAGE, OneLineParser


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="sonarnav",
        description="Sonar certainty-grid mapping and VFH-family navigation for a "
                    "quadrotor: fly, inspect and evaluate.")
    parser.add_argument("--version", action="version", version=f"sonarnav {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for commands in (flight, worlds, planners, bench, montecarlo, config, mavlink):
        commands.add_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version or a usage error (one line, exit 2)
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    try:
        status: int = args.func(args)
        return status
    except KeyboardInterrupt:
        print("sonarnav: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of our output went away (e.g. `| head`): stop quietly, and keep
        # Python from complaining again when it flushes stdout at exit
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except (ValueError, OSError) as exc:
        if isinstance(exc, ValueError) or exc.filename is None:
            message = str(exc)
        else:
            message = f"{exc.filename}: {exc.strerror}"
        print(f"sonarnav: error: {' '.join(message.split())}", file=sys.stderr)
        return EXIT_USAGE
