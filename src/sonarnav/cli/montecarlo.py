"""Sub-commands of the Monte Carlo evaluation: ``montecarlo``, ``report``, ``reproduce``.

Bad input (unknown planner or world, a bad tasks CSV, a results DB of another schema, an
unreachable Dask scheduler) raises a ``ValueError`` before anything is written to the DB;
``cli.main`` turns it into one line on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import csv
import json
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from pathlib import Path

from sonarnav.cli.common import (
    CliError,
    add_config_options,
    add_executor_options,
    bounded_int,
    config_from_args,
    seed_value,
    write_config,
)
from sonarnav.cli.paths import output_file, output_folder
from sonarnav.config import PRESETS, Config
from sonarnav.evaluation.experiment import (
    MAX_EPISODES,
    Experiment,
    ExperimentError,
    WorkerPool,
    default_workers,
    make_experiment,
    open_executor,
    random_experiment,
    run_experiment,
)
from sonarnav.evaluation.replay import record_failures
from sonarnav.evaluation.store import ResultStore, StoreError, check_compatible
from sonarnav.evaluation.tasks import BENCHMARKS, read_tasks_csv
from sonarnav.recording.mcap_recorder import require_mcap

COURSES = ("course-a", "course-b", "course-c", "course-d")
REPRODUCE_PLANNERS = ("vfh", "vfh-star")
REPRODUCE_PRESETS = tuple(PRESETS)          # default and thesis-literal, side by side


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``montecarlo``, ``report`` and ``reproduce`` on the ``sonarnav``
    sub-parsers ``sub``."""
    _add_montecarlo(sub)
    rep = sub.add_parser(
        "report", help="tables and figures from a results DB",
        description="Success table per course and overall (95 %% Wilson intervals), "
                    "failure reasons, path length relative to the shortest path, paired "
                    "comparison; with --out also figures, JSON, CSV and the parameters.")
    rep.add_argument("db", metavar="DB", help="results DB written by `sonarnav montecarlo`")
    rep.add_argument("--experiment", metavar="ID",
                     help="experiment id (default: the latest one in the DB)")
    rep.add_argument("--json", action="store_true", help="print the JSON summary")
    rep.add_argument("--out", metavar="DIR", help="write report.md, summary.json, "
                     "episodes.csv, params.yaml and the figures into DIR")
    rep.add_argument("--config-out", metavar="FILE",
                     help="write the experiment's parameters as a --config file (TOML if "
                          "FILE ends .toml, else YAML; - for stdout), to reproduce it")
    rep.set_defaults(func=cmd_report)

    rp = sub.add_parser(
        "reproduce", help="the thesis's Table 5.1 experiment, with its report",
        description="VFH and VFH* on course-a … course-d, 25 random start/goal pairs each "
                    "(thesis §5.3), with the default parameters and with thesis-literal ones "
                    "(every addition off; --preset runs one of them), on the same tasks and "
                    "noise seeds; writes DIR/presets.md (the two side by side) and a report "
                    "per preset into DIR/PRESET/. Running it again continues an unfinished "
                    "run.")
    rp.add_argument("--out", default="reproduce", metavar="DIR",
                    help="output folder (default ./reproduce); holds results.db")
    rp.add_argument("--seed", type=seed_value, default=0,
                    help="experiment seed in [0, 2**63 - 1] (default 0)")
    rp.add_argument("--runs", type=runs_value, default=25, metavar="N",
                    help="random tasks per course (default 25, as the thesis)")
    add_executor_options(rp)
    rp.add_argument("--json", action="store_true", help="print the JSON summary")
    add_config_options(rp)
    rp.set_defaults(func=cmd_reproduce)


def _add_montecarlo(sub: argparse._SubParsersAction) -> None:
    mc = sub.add_parser(
        "montecarlo", help="run a Monte Carlo experiment into a results DB",
        description="Fly every planner on the same tasks with the same sensor-noise seeds "
                    "(paired) and store one row per episode in an SQLite DB, committed as "
                    "each episode finishes.")
    source = mc.add_mutually_exclusive_group(required=True)
    source.add_argument("--worlds", nargs="+", metavar="WORLD",
                        help="worlds (built-in names or map files) to draw random start/goal "
                             "pairs in; --runs pairs per world")
    source.add_argument("--tasks", metavar="FILE",
                        help="tasks CSV: world,start_x,start_y,start_yaw,goal_x,goal_y "
                             "(m, yaw in rad; world relative to the CSV); extra columns are "
                             "kept")
    source.add_argument("--benchmark", choices=sorted(BENCHMARKS),
                        help="a benchmark's tasks and rules: barn = " + BENCHMARKS["barn"].about
                             + f" (goal radius {BENCHMARKS['barn'].goal_tolerance_m:g} m, "
                             f"{BENCHMARKS['barn'].time_limit_s:g} s; --goal-tolerance and "
                             "--time-limit override them)")
    mc.add_argument("--planners", nargs="+", default=list(REPRODUCE_PLANNERS),
                    metavar="NAME", help="planners to compare (default: vfh vfh-star)")
    mc.add_argument("--runs", type=runs_value, metavar="N",
                    help="with --worlds: random tasks per world (default 25); with --tasks: "
                         "runs of each task with fresh sensor noise (default 1)")
    mc.add_argument("--seed", type=seed_value, default=0,
                    help="experiment seed in [0, 2**63 - 1] (default 0)")
    mc.add_argument("--db", default="montecarlo.db", metavar="FILE",
                    help="SQLite results DB (default ./montecarlo.db)")
    add_executor_options(mc)
    mc.add_argument("--resume", action="store_true",
                    help="continue an experiment already in the DB, skipping finished "
                         "episodes")
    mc.add_argument("--record-failures", metavar="DIR",
                    help="fly every failed episode (collision, trapped, timeout) again and "
                         "write it as an MCAP recording into DIR (needs sonarnav[record])")
    mc.add_argument("--json", action="store_true", help="print the JSON summary")
    add_config_options(mc)
    mc.set_defaults(func=cmd_montecarlo)


# --------------------------------------------------------------------------- running

def runs_value(text: str) -> int:
    """``--runs``: an integer in [1, MAX_EPISODES]."""
    return bounded_int(text, 1, MAX_EPISODES)


def _read_tasks(path: Path) -> list:
    """``read_tasks_csv`` (which bounds the file) with CSV errors in one line. A tasks
    file reached through a symbolic link names its maps relative to where it is."""
    try:
        return read_tasks_csv(path.resolve() if path.is_symlink() else path)
    except csv.Error as exc:
        raise CliError(f"tasks file {path}: not a readable CSV file ({exc})") from None


def _check_executor(args: argparse.Namespace) -> None:
    if args.workers is not None and args.dask not in (None, "local"):
        raise CliError("--workers sets the number of local processes (or of --dask local "
                       "workers); a remote Dask cluster has its own workers, drop --workers")


# --------------------------------------------------------------------------- executors

@contextmanager
def _local_pool(args: argparse.Namespace) -> Iterator[WorkerPool | None]:
    """The local worker pool of ``--workers N`` (N ≥ 2, the default: every core), started
    at once so that its workers warm up while the tasks are built; None for one worker
    or Dask (``_run`` opens those)."""
    if args.dask is not None or (args.workers or default_workers()) == 1:
        yield None
        return
    with WorkerPool(args.workers or default_workers(), planners=args.planners) as pool:
        yield pool


class _Terminated(KeyboardInterrupt):
    """SIGTERM during a run: stopped as Ctrl-C stops it (workers and cluster closed, the
    stored count printed), exit status 143."""


@contextmanager
def _sigterm_interrupts() -> Iterator[None]:
    """While an experiment runs, SIGTERM raises ``_Terminated`` instead of ending the
    process on the spot, so that the executor is closed on the way out (Python runs no
    cleanup on a default SIGTERM; the workers would still end by themselves)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise _Terminated

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _run(experiment: Experiment, db: Path, *, workers: int | None, dask: str | None,
         resume: bool, quiet: bool, strict_resume: bool = False,
         executor=None) -> None:
    """Check the DB, start the executor (unless one is given, to run several experiments
    on it), run with a progress bar (on a terminal, not with ``quiet``); the DB is
    untouched on bad input. With ``strict_resume`` (``montecarlo --resume``), the
    experiment must already be in the DB, or the DB empty: a resume with other settings
    is refused with what differs."""
    # lazy: tqdm is needed only once an experiment starts, not for `sonarnav --help`
    from tqdm import tqdm

    done = 0
    if check_compatible(db):
        with ResultStore(db, create=False) as store:
            eid = experiment.match_store(store)   # also under an older sonarnav's id
            done = len(store.finished(eid))
            if strict_resume:
                _check_resume(store, experiment)
        if done and not resume:
            raise StoreError(f"results DB {db} already holds {done} episodes of experiment "
                             f"{eid}; add --resume to continue it or choose another --db")
    else:
        db.parent.mkdir(parents=True, exist_ok=True)
    eid = experiment.experiment_id
    total = experiment.n_episodes
    tally: dict[str, list[int]] = {p: [0, 0] for p in experiment.planners}
    opened = (nullcontext(executor) if executor is not None
              else open_executor(workers, dask, planners=experiment.planners))

    with _sigterm_interrupts(), opened as executor, ResultStore(db) as store, \
            tqdm(total=total, initial=done, unit="episode", disable=True if quiet else None,
                 desc=f"experiment {eid}", dynamic_ncols=True) as bar:
        def on_result(row: dict) -> None:
            counts = tally[row["planner"]]
            counts[0] += row["outcome"] == "reached"
            counts[1] += 1
            bar.set_postfix_str(" · ".join(f"{p} {k}/{n}" for p, (k, n) in tally.items()),
                                refresh=False)
            bar.update()

        try:
            run_experiment(experiment, store, executor=executor, resume=resume,
                           on_result=on_result)
        except KeyboardInterrupt as exc:
            stored = len(store.finished(eid))
            how = "terminated" if isinstance(exc, _Terminated) else "interrupted"
            print(f"sonarnav: {how}; {stored} of {total} episodes are stored in {db}, "
                  "run the same command with --resume to continue", file=sys.stderr)
            raise SystemExit(143 if isinstance(exc, _Terminated) else 130) from None
        except (ExperimentError, StoreError) as exc:
            stored = len(store.finished(eid))
            print(f"sonarnav: error: {exc} ({stored} of {total} episodes are stored)",
                  file=sys.stderr)
            raise SystemExit(2) from None


def _check_resume(store: ResultStore, experiment: Experiment) -> None:
    """``--resume`` continues an experiment already in the DB with the same settings;
    refuse anything else, saying what differs from the latest stored experiment."""
    eid = experiment.experiment_id
    stored = [e["experiment_id"] for e in store.experiments()]
    target = eid if eid in stored else (stored[-1] if stored else None)
    if target is None:
        return
    differs = store.differences(target, experiment.definition())
    if not differs and target != eid:
        differs = [f"the tasks (experiment {target} stored, {eid} given: other tasks, or "
                   "the same with a map file changed)"]
    if differs:
        raise StoreError(f"--resume: results DB {store.path} holds experiment {target} with "
                         f"other settings: {'; '.join(differs[:6])}"
                         f"{' …' if len(differs) > 6 else ''}; repeat its command to continue "
                         "it, or give another --db")


def _episode_errors(rows: list[dict]) -> str | None:
    """One line about the episodes that ended in an error, or None."""
    errors = [r for r in rows if r["outcome"] == "error"]
    if not errors:
        return None
    first = errors[0]
    return (f"{len(errors)} of {len(rows)} episodes ended in an error; the first, "
            f"{first['planner']} on task {first['task_id']} run {first['run']}: "
            f"{' '.join(str(first['message']).split())}")


def _summary_json(summary: dict, eid: str, db: Path) -> str:
    """The ``--json`` output: the summary headed by the experiment id and DB path (the
    same document as the report's summary.json)."""
    return json.dumps({"experiment_id": eid, "db": str(db)} | summary, indent=1)


def cmd_montecarlo(args: argparse.Namespace) -> int:
    # lazy: sonarnav.evaluation.summary imports scipy.stats (~0.5 s), which
    # `sonarnav --help` need not load
    from sonarnav.evaluation.summary import success_table, summarize

    _check_executor(args)
    output_file(args.db, "--db")
    if args.record_failures is not None:
        output_folder(args.record_failures, "--record-failures")
    if args.benchmark:              # the benchmark's rules unless given explicitly
        rules = BENCHMARKS[args.benchmark]
        if args.goal_tolerance is None:
            args.goal_tolerance = rules.goal_tolerance_m
        if args.time_limit is None:
            args.time_limit = rules.time_limit_s
    config = config_from_args(args)
    check_compatible(args.db)   # an unusable DB is refused before the tasks are built
    with _local_pool(args) as pool:
        if args.worlds:
            experiment = random_experiment(args.worlds, args.planners,
                                           n_tasks=args.runs or 25, seed=args.seed,
                                           config=config)
        elif args.benchmark:
            experiment = make_experiment(read_tasks_csv(BENCHMARKS[args.benchmark].tasks),
                                         args.planners, runs=args.runs or 1, seed=args.seed,
                                         config=config,
                                         description=f"benchmark {args.benchmark}")
        else:
            experiment = make_experiment(_read_tasks(Path(args.tasks)), args.planners,
                                         runs=args.runs or 1, seed=args.seed, config=config,
                                         description=f"tasks file {args.tasks}")
        db = Path(args.db)
        if args.record_failures is not None:   # the optional extra: fail before the run
            require_mcap("--record-failures")
        _run(experiment, db, workers=args.workers, dask=args.dask, resume=args.resume,
             quiet=args.json, strict_resume=args.resume, executor=pool)
    with ResultStore(db, create=False) as store:
        rows = store.episodes(experiment.experiment_id)
    summary = summarize(rows)
    recorded = ([] if args.record_failures is None
                else record_failures(rows, config, args.record_failures))
    if args.json:
        if args.record_failures is not None:
            summary = summary | {"recordings": [str(p) for p in recorded]}
        print(_summary_json(summary, experiment.experiment_id, db))
    else:
        print("\n".join(success_table(summary)))
        print(f"experiment {experiment.experiment_id} in {db}; `sonarnav report {db} --out "
              "DIR` writes the full report and figures")
        for path in recorded:
            print(f"wrote {path}")
    errors = _episode_errors(rows)
    if errors:
        print(f"sonarnav: error: {errors}", file=sys.stderr)
        return 1
    return 0


# --------------------------------------------------------------------------- reporting

def _pick_experiment(store: ResultStore, wanted: str | None) -> str:
    ids: list[str] = [e["experiment_id"] for e in store.experiments()]
    if not ids:
        raise StoreError(f"results DB {store.path} holds no experiment yet")
    if wanted is None:
        return ids[-1]
    if wanted not in ids:
        raise StoreError(f"results DB {store.path} has no experiment {wanted!r} "
                         f"(it has: {', '.join(ids)})")
    return wanted


def _planned(experiment: dict) -> int:
    """Episodes a stored experiment definition asks for: tasks × runs × planners."""
    return experiment["n_tasks"] * experiment["runs"] * len(json.loads(experiment["planners"]))


def cmd_report(args: argparse.Namespace) -> int:
    # lazy: sonarnav.evaluation.summary imports scipy.stats (~0.5 s), which
    # `sonarnav --help` need not load
    from sonarnav.evaluation.summary import markdown_report, summarize

    if args.out:
        output_folder(args.out, "--out")
    if args.config_out and args.config_out != "-":
        output_file(args.config_out, "--config-out", (".yaml", ".yml", ".toml"))
    with ResultStore(args.db, create=False) as store:
        eid = _pick_experiment(store, args.experiment)
        rows = store.episodes(eid)
        planned = _planned(store.experiment(eid))
        if not rows:
            raise StoreError(f"results DB {store.path}: experiment {eid} has no episodes yet "
                             f"(0 of {planned} stored); run its `sonarnav montecarlo` "
                             "command again with --resume to continue it")
        if len(rows) < planned:
            print(f"sonarnav: note: experiment {eid} is partial, {len(rows)} of {planned} "
                  "episodes stored; `sonarnav montecarlo … --resume` continues it",
                  file=sys.stderr)
        written = []
        if args.config_out:
            params = json.loads(store.experiment(eid)["params"])
            path = write_config(Config.from_dict(params), args.config_out)
            if args.config_out != "-":
                written.append(path)
        if args.out:
            # lazy: sonarnav.plotting imports matplotlib, needed only for the figures
            from sonarnav.plotting.report import write_report

            written += write_report(store, eid, Path(args.out))
        summary = summarize(rows)
        if args.json:
            print(_summary_json(summary, eid, store.path))
        else:
            print(markdown_report(summary, rows, title=f"Monte Carlo results, experiment "
                                                       f"{eid}"), end="")
            for path in written:
                print(f"wrote {path}")
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    # lazy: sonarnav.evaluation.summary imports scipy.stats (~0.5 s) and
    # sonarnav.plotting imports matplotlib, which `sonarnav --help` need not load
    from sonarnav.evaluation.summary import preset_table, summarize
    from sonarnav.plotting.report import write_report

    _check_executor(args)
    names = [args.preset] if args.preset else list(REPRODUCE_PRESETS)
    configs = {name: config_from_args(args, name) for name in names}   # refuse bad input first
    out = output_folder(args.out, "--out")
    db = out / "results.db"
    summaries, written, ids = {}, [], {}
    # one executor for every preset, started before their tasks are built
    with open_executor(args.workers, args.dask, planners=REPRODUCE_PLANNERS) as executor:
        for name, config in configs.items():
            experiment = random_experiment(COURSES, REPRODUCE_PLANNERS, n_tasks=args.runs,
                                           seed=args.seed, config=config)
            _run(experiment, db, workers=args.workers, dask=args.dask, resume=True,
                 quiet=args.json, executor=executor)
            ids[name] = experiment.experiment_id
            with ResultStore(db, create=False) as store:
                written += write_report(store, experiment.experiment_id, out / name)
                summaries[name] = summarize(store.episodes(experiment.experiment_id))
    table = preset_table(summaries)
    written.append(_write_presets(out / "presets.md", table, ids, args))
    if args.json:
        print(json.dumps({"db": str(db), "presets": {
            name: {"experiment_id": ids[name]} | summary
            for name, summary in summaries.items()}}, indent=1))
    else:
        print("\n".join(table))
        for path in written:
            print(f"wrote {path}")
    return 0


def _write_presets(path: Path, table: list[str], ids: dict[str, str],
                   args: argparse.Namespace) -> Path:
    """``presets.md``: the success table of every preset side by side, with the command."""
    lines = ["# Table 5.1, reproduced", "",
             f"`sonarnav reproduce --seed {args.seed} --runs {args.runs}`: VFH and VFH* on "
             "the same random tasks and noise seeds with each parameter preset (`default`: "
             "the thesis's parameters with this project's additions; `thesis-literal`: "
             "every addition off, docs/additions.md). Each preset's full report is in its "
             "own folder.", "",
             *table, "",
             *(f"* `{name}`: experiment `{eid}`, report in `{name}/report.md`"
               for name, eid in ids.items()), ""]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(lines), encoding="utf-8")
    return path
