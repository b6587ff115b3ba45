"""The ``planners`` sub-command: the planners of the registry, with their aliases."""

from __future__ import annotations

import argparse
import json

from sonarnav.planning import planner_aliases, planner_names, planner_summary


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``planners`` on the ``sonarnav`` sub-parsers ``sub``."""
    planners = sub.add_parser("planners", help="list the registered planners",
                              description="Every planner the registry holds (built-in ones "
                                          "and any registered by imported code), with its "
                                          "aliases and what it is.")
    planners.add_argument("--json", action="store_true", help="print JSON")
    planners.set_defaults(func=cmd_planners)


def cmd_planners(args: argparse.Namespace) -> int:
    rows = [{"name": name, "aliases": planner_aliases(name), "summary": planner_summary(name)}
            for name in planner_names()]
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    width = max(len(r["name"]) for r in rows)
    for r in rows:
        aliases = f" (also {', '.join(r['aliases'])})" if r["aliases"] else ""
        print(f"{r['name']:<{width}}  {r['summary']}{aliases}")
    return 0
