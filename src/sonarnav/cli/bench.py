"""The ``bench`` sub-command: median timings of the kernels, planners and episodes."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from sonarnav.cli.common import CliError, add_config_options, config_from_args
from sonarnav.evaluation.bench import format_report, run_benchmarks


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``bench`` on the ``sonarnav`` sub-parsers ``sub``."""
    bench = sub.add_parser("bench", help="time the kernels, planners and episodes",
                           description="Median timings of sensing, each planner's decision "
                                       "and whole episodes, with ratios to the thesis.")
    bench.add_argument("--repeat", type=int, default=20, help="repeats per timing (20)")
    bench.add_argument("--json", action="store_true", help="print JSON")
    bench.add_argument("--out", metavar="FILE", help="also write the JSON to FILE")
    add_config_options(bench)
    bench.set_defaults(func=cmd_bench)


def cmd_bench(args: argparse.Namespace) -> int:
    # lazy: tqdm is needed only once the timings start, not for `sonarnav --help`
    from tqdm import tqdm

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
