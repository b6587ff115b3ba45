"""The ``bench`` sub-command: medians, p95 and p99 of the planners, kernels and episodes."""

from __future__ import annotations

import argparse
import json

from sonarnav.cli.common import add_config_options, config_from_args
from sonarnav.cli.paths import output_file
from sonarnav.evaluation.bench import BenchPlan, format_report, run_benchmarks


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``bench`` on the ``sonarnav`` sub-parsers ``sub``."""
    bench = sub.add_parser("bench", help="time the planners, kernels and episodes",
                           description="Median, p95 and p99 timings of each planner's "
                                       "decision and of the sensing kernels over a fixed "
                                       "corpus of recorded decision states; whole episodes, "
                                       "Monte Carlo throughput, cold start and the cost "
                                       "against world size and grid cell size.")
    bench.add_argument("--quick", action="store_true",
                       help="smaller corpus and fewer repeats (under 2 minutes)")
    bench.add_argument("--json", action="store_true", help="print JSON")
    bench.add_argument("--out", metavar="FILE", help="also write the JSON to FILE")
    add_config_options(bench)
    bench.set_defaults(func=cmd_bench)


def cmd_bench(args: argparse.Namespace) -> int:
    # lazy: tqdm is needed only once the timings start, not for `sonarnav --help`
    from tqdm import tqdm

    out = None if args.out is None else output_file(args.out, "--out", (".json",))
    plan = BenchPlan.quick() if args.quick else BenchPlan()
    with tqdm(desc="bench", disable=True if args.json else None, leave=False,
              bar_format="{desc} {elapsed}") as bar:
        report = run_benchmarks(config_from_args(args), plan=plan,
                                progress=lambda name: bar.set_description(f"bench: {name}"))
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(report, indent=2) + "\n")
    print(json.dumps(report, indent=2) if args.json else format_report(report))
    return 0
