"""Sub-command ``config show``: every parameter with its value, unit, range and meaning."""

from __future__ import annotations

import argparse
import sys

from sonarnav.cli.common import (
    CONFIG_FORMATS,
    add_config_options,
    config_from_args,
    format_config,
)


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``config`` (with its sub-command ``show``) on the ``sonarnav`` sub-parsers."""
    config = sub.add_parser("config", help="show the parameters",
                            description="Inspect parameter sets.")
    actions = config.add_subparsers(dest="action", required=True, metavar="ACTION")
    show = actions.add_parser(
        "show", help="every parameter with its value, unit, range and meaning",
        description="Print the effective parameters (a preset, then --config and --set) "
                    "as a YAML or TOML file that --config reads back; each line's comment "
                    "gives the unit, the accepted range and what the parameter means.")
    show.add_argument("--format", choices=CONFIG_FORMATS, default="yaml",
                      help="output format (default yaml)")
    add_config_options(show)
    show.set_defaults(func=cmd_show)


def cmd_show(args: argparse.Namespace) -> int:
    sys.stdout.write(format_config(config_from_args(args), args.format))
    return 0
