"""The benchmarks behind ``sonarnav bench``: means, medians, p95 and p99 over a fixed
corpus.

Planner decisions and the sensing kernels are timed on the decision states and readings
recorded from short VFH* flights (``bench_corpus``); whole episodes, a small Monte Carlo
experiment on 1 and 2 workers, a cold start and the cost against world size and grid
cell size are timed end to end. Targets, from the thesis (§5.3): one VFH* decision took
0.15 s in MATLAB and the on-board goal is 5 Hz (0.2 s per decision).
"""

from __future__ import annotations

import copy
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.evaluation.bench_corpus import (
    Corpus,
    build_corpus,
    fly,
    percentiles,
    square_world,
    warm,
)
from sonarnav.evaluation.experiment import (
    WorkerPool,
    open_executor,
    random_experiment,
    run_experiment,
    warm_up,
)
from sonarnav.evaluation.indoor import generate_suite
from sonarnav.evaluation.store import ResultStore
from sonarnav.geometry import Pose
from sonarnav.planning import make_planner, planner_names
from sonarnav.planning.base import map_config
from sonarnav.planning.route import plan_route
from sonarnav.planning.route_incremental import IncrementalRoute
from sonarnav.planning.vfh_star_global import GlobalVFHStarPlanner
from sonarnav.sensing.sonar import Beam, nearest_echo
from sonarnav.sim.conditions import Collision, Tick
from sonarnav.types import VehicleState
from sonarnav.world import World, load_world

THESIS_DECISION_S = 0.15      # one VFH* iteration in MATLAB, thesis §5.3
ONBOARD_BUDGET_S = 0.2        # 5 Hz on-board target, thesis §5.3
DEPTHS = tuple(range(1, 8))   # planner.n_g of vfh_star_depth_ms
EPISODE_WORLD = "course-a"
# the route layer's worlds: a course, a generated office, a BARN world, and a 40 m square
# (284 000 cells of route.map_cell_m = 0.075 m)
ROUTE_WORLDS = ("course-a", "office", "barn-0", "square-40m")
ROUTE_PLANNER = GlobalVFHStarPlanner.name

COLD_START = """
import numpy as np
from sonarnav.config import Config
from sonarnav.planning import make_planner
from sonarnav.sim import run_episode
from sonarnav.world import World, load_world
c = Config().with_overrides(["sim.time_limit_s=2"])
run_episode(load_world("course-a"), make_planner("vfh-star", c), c,
            np.random.default_rng(0), record=False)
"""

WORLD_PREP = """
import resource, sys, time
import numpy as np
started = time.perf_counter()
from sonarnav.config import Config
from sonarnav.evaluation.bench_corpus import square_world
from sonarnav.evaluation.tasks import sample_tasks
world = square_world(float(sys.argv[1]), 0.05)
sample_tasks(world, int(sys.argv[2]), np.random.default_rng(0), Config())
print(time.perf_counter() - started, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


@dataclass(frozen=True)
class BenchPlan:
    """How much to measure: corpus size, repeats and the end-to-end runs."""

    corpus_s: float = 30.0              # simulated seconds of each corpus flight
    per_world: int = 100                # decision states kept per corpus flight (<= 150)
    passes: int = 5                     # passes of every planner over the corpus
    kernel_passes: int = 10             # passes of the kernels over the readings/states
    episode_s: float = 120.0            # time limit of the whole-episode runs (s)
    mc_tasks: int = 12                  # random tasks of the Monte Carlo experiment
    mc_time_s: float = 30.0             # their time limit (s)
    mc_workers: tuple[int, ...] = (1, 2)
    cold_runs: int = 5
    sizes_m: tuple[float, ...] = (10.0, 50.0, 100.0, 200.0)
    prep_size_m: float = 200.0          # side of the world of world_prep (m)
    prep_tasks: int = 25                # random tasks it samples
    cells_m: tuple[float, ...] = (0.1, 0.15, 0.3)
    size_flight_s: float = 20.0         # simulated seconds of each world-size flight
    route_s: float = 60.0               # time limit of the route-layer flights (s)
    route_full_every: int = 1           # the full replan is timed at every k-th plan
    route_worlds: tuple[str, ...] = ROUTE_WORLDS

    @classmethod
    def quick(cls) -> BenchPlan:
        return cls(corpus_s=15.0, per_world=30, passes=2, kernel_passes=3, episode_s=30.0,
                   mc_tasks=6, mc_time_s=20.0, cold_runs=1, size_flight_s=10.0,
                   route_s=30.0, route_full_every=3)

    @classmethod
    def tiny(cls) -> BenchPlan:
        """For the tests: every key, in a few seconds."""
        return cls(corpus_s=1.0, per_world=2, passes=1, kernel_passes=1, episode_s=1.0,
                   mc_tasks=1, mc_time_s=1.0, cold_runs=1, sizes_m=(10.0,),
                   cells_m=(0.3,), size_flight_s=1.0, prep_size_m=10.0, prep_tasks=2,
                   route_s=1.0, route_worlds=("course-a",))


def machine_info() -> dict:
    """CPU model, core count, Python and NumPy versions."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count() or 1, "python": platform.python_version(),
            "numpy": np.__version__}


def decision_times(corpus: Corpus, name: str, config: Config, passes: int) -> list[float]:
    """Wall time (s) of every decision of planner ``name`` over the corpus, each flight's
    states in order after a reset (so kept state evolves as in flight)."""
    planner = make_planner(name, config)
    times = []
    for _ in range(passes):
        for group in corpus.by_world().values():
            planner.reset(np.random.default_rng(0))
            for s in group:
                observation = s.observation(config)
                started = time.perf_counter()
                planner.decide(observation)
                times.append(time.perf_counter() - started)
    return times


def _timed(calls: Sequence[Callable[[], object]], passes: int) -> list[float]:
    """Wall time (s) of every call, ``passes`` times over (after one warm-up call)."""
    if calls:
        calls[0]()
    times = []
    for _ in range(passes):
        for call in calls:
            started = time.perf_counter()
            call()
            times.append(time.perf_counter() - started)
    return times


def kernel_times(corpus: Corpus, config: Config, passes: int) -> dict[str, dict]:
    """sonar_us (one beam's nearest echo), certainty_update_us (one reading voted) and
    collision_check_us (one physics tick's swept-disc test at v_max), in µs."""
    beam = Beam.from_config(config.sonar)
    sonar = [lambda w=corpus.worlds[n], r=r: nearest_echo(w.surface, r.x, r.y, r.heading, beam)
             for n, r in corpus.readings]
    scratch = {n: copy.deepcopy(g[0].grid) for n, g in corpus.by_world().items()}
    update = [lambda g=scratch[n], r=r: g.update(r) for n, r in corpus.readings]
    step_m = config.vehicle.max_speed_mps * config.sim.physics_dt_s
    collision = {n: Collision(w, config.vehicle.radius_m) for n, w in corpus.worlds.items()}
    ticks = []
    for s in corpus.states:
        after = VehicleState(s.state.x + step_m * detmath.cos(s.state.yaw),
                             s.state.y + step_m * detmath.sin(s.state.yaw), s.state.yaw)
        ticks.append(partial(collision_tick, corpus.worlds[s.world], collision[s.world],
                             s.state, after, step_m, config.vehicle.radius_m))
    return {"sonar_us": percentiles(_timed(sonar, passes), 1e6),
            "certainty_update_us": percentiles(_timed(update, passes), 1e6),
            "collision_check_us": percentiles(_timed(ticks, passes), 1e6)}


def collision_tick(world, collision: Collision, before: VehicleState, after: VehicleState,
                   step_m: float, radius_m: float) -> bool:
    """What a physics tick does to detect a collision, as the ``Simulator`` does it: the
    clearance at the new position, then the swept-disc test when that is within a step."""
    clearance = world.clearance(after.x, after.y) - radius_m
    return collision.check(Tick(1, 0.0, before, after, step_m, clearance, (0.0, 0.0)))


def episode_speeds(config: Config, seconds: float) -> dict[str, dict]:
    """A whole episode of every planner on ``EPISODE_WORLD`` (time limit ``seconds``):
    outcome, simulated and wall time (s) and their ratio."""
    world = warm(load_world(EPISODE_WORLD))
    out = {}
    for name in planner_names():
        started = time.perf_counter()
        sim = fly(world, name, config, 1, seconds)
        wall = time.perf_counter() - started
        out[name] = {"world": world.name, "outcome": sim.outcome, "sim_s": sim.t_s,
                     "wall_s": wall, "sim_s_per_s": sim.t_s / wall}
    return out


MC_PLANNERS = ("vfh-plus", "vfh-star")


def montecarlo_rate(config: Config, plan: BenchPlan) -> tuple[dict[str, float],
                                                             dict[str, float]]:
    """Episodes per wall second of a small fixed random experiment (VFH+ and VFH* on
    course-a) for each worker count, once the executor is up and warm, and the seconds
    (wall) it took to get there: a pool starts once for any number of experiments, so
    the two are reported apart. One worker is this process, warmed up the same way."""
    cfg = config.with_overrides([f"sim.time_limit_s={plan.mc_time_s}"])
    experiment = random_experiment(["course-a"], list(MC_PLANNERS),
                                   n_tasks=plan.mc_tasks, seed=0, config=cfg)
    rates, starts = {}, {}
    for workers in plan.mc_workers:
        with (tempfile.TemporaryDirectory() as folder,
              ResultStore(Path(folder) / "bench.db") as store):
            started = time.perf_counter()
            with open_executor(workers, planners=MC_PLANNERS) as executor:
                if isinstance(executor, WorkerPool):
                    executor.wait_ready()
                else:
                    warm_up(MC_PLANNERS)
                ready = time.perf_counter()
                n = run_experiment(experiment, store, executor=executor)
                rates[str(workers)] = n / (time.perf_counter() - ready)
            starts[str(workers)] = ready - started
    return rates, starts


def cold_start(runs: int, *, compiled: bool = False) -> float:
    """Median wall time (s) of a fresh interpreter importing sonarnav and flying 2 s: the
    first run after an install (the compiled kernels built into an empty cache), or with
    ``compiled`` the kernels already in the on-disk cache of this installation."""
    times = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ)
            if not compiled:
                env["NUMBA_CACHE_DIR"] = cache
            started = time.perf_counter()
            subprocess.run([sys.executable, "-c", COLD_START], check=True,
                           capture_output=True, env=env)
            times.append(time.perf_counter() - started)
    return float(np.median(times))


def world_prep(size_m: float, n_tasks: int) -> dict[str, float]:
    """A fresh interpreter building a ``size_m`` square world (0.05 m truth cells) and
    sampling ``n_tasks`` random tasks: wall seconds (imports included) and peak memory."""
    out = subprocess.run([sys.executable, "-c", WORLD_PREP, str(size_m), str(n_tasks)],
                         check=True, capture_output=True, text=True).stdout.split()
    return {"size_m": size_m, "tasks": n_tasks, "seconds": float(out[0]),
            "peak_gb": int(out[1]) * 1024 / 1e9}


def _size_row(world, config: Config, seconds: float) -> dict:
    warm(world)
    started = time.perf_counter()
    sim = fly(world, "vfh-star", config, 0, seconds)
    wall = time.perf_counter() - started
    return {"decision_ms": percentiles(sim.decision_times, 1e3)["median"],
            "sim_s_per_s": sim.t_s / wall, "grid_cells": int(sim.grid.counts.size)}


def world_size(config: Config, plan: BenchPlan) -> dict[str, dict]:
    """VFH* flights of ``plan.size_flight_s``: median decision (ms), simulated s per wall s
    and certainty-grid cells against the side of a square world and the grid cell size
    (course-a)."""
    sizes = {f"{size:g}": _size_row(square_world(size), config, plan.size_flight_s)
             for size in plan.sizes_m}
    course = load_world("course-a")
    cells = {f"{cell:g}": _size_row(course, config.with_overrides([f"grid.cell_m={cell}"]),
                                    plan.size_flight_s)
             for cell in plan.cells_m}
    return {"size_m": sizes, "cell_m": cells}


def route_world(name: str, config: Config) -> tuple[World, Pose, tuple[float, float]]:
    """A world of ``ROUTE_WORLDS`` with its start and goal: a built-in world's own, the
    first task of the first generated office of seed 0, or ``square_world`` of the size."""
    if name == "office":
        item = next(generate_suite(["office"], 0, 1, config, tasks_per_world=1))
        return item.world, item.tasks[0].start, item.tasks[0].goal
    if name.startswith("square-"):
        world = square_world(float(name.removeprefix("square-").removesuffix("m")), 0.05)
    else:
        world = load_world(name)
    assert world.start is not None and world.goal is not None
    return world, world.start, world.goal


def route_layer(config: Config, plan: BenchPlan) -> dict[str, dict]:
    """The route layer of ``vfh-star-global`` flying each of ``plan.route_worlds`` twice,
    the same flight: once as it flies (its decisions (ms), simulated s per wall s), once
    with every plan (incremental, as flown) timed and, at every
    ``plan.route_full_every``-th plan, ``route.plan_route`` on the same grid, start,
    goal, previous route and visits (the full replan it repairs instead)."""
    cfg = config.with_overrides([f"sim.time_limit_s={plan.route_s}"])
    warm_up([ROUTE_PLANNER])
    planner = GlobalVFHStarPlanner(cfg)             # plan_route's kernels loaded too
    _timed_plans(planner.engine, 1)
    fly(warm(load_world(EPISODE_WORLD)), planner, cfg, 0, 2.0)
    out = {}
    for name in plan.route_worlds:
        world, start, goal = route_world(name, config)
        warm(world)
        started = time.perf_counter()
        sim = fly(world, ROUTE_PLANNER, cfg, 0, plan.route_s, start=start, goal=goal)
        wall = time.perf_counter() - started
        planner = GlobalVFHStarPlanner(cfg)
        incremental, full = _timed_plans(planner.engine, plan.route_full_every)
        fly(world, planner, cfg, 0, plan.route_s, start=start, goal=goal)
        out[name] = {"grid_cells": int(sim.grid.counts.size), "plans": len(incremental),
                     "outcome": sim.outcome, "sim_s": sim.t_s,
                     "incremental_ms": percentiles(incremental, 1e3),
                     "full_ms": percentiles(full, 1e3),
                     "decision_ms": percentiles(sim.decision_times, 1e3),
                     "sim_s_per_s": sim.t_s / wall}
    return out


def _timed_plans(engine, full_every: int) -> tuple[list[float], list[float]]:
    """Wrap ``engine.plan`` (an ``IncrementalRoute``'s) so that each plan's wall time (s)
    goes to the first list and, every ``full_every``-th plan, that of ``plan_route`` for
    the same arguments to the second."""
    assert isinstance(engine, IncrementalRoute)
    incremental: list[float] = []
    full: list[float] = []
    plan_now = engine.plan
    previous: list = [None]

    def timed(grid, start_xy, goal_xy, t_s, yaw=0.0):
        if len(incremental) % full_every == 0:
            visits = None if engine.visits is None else engine.visits.copy()
            started = time.perf_counter()
            plan_route(grid, start_xy, goal_xy, engine.route, engine.radius_m, t_s,
                       previous=previous[0], visits=visits)
            full.append(time.perf_counter() - started)
        started = time.perf_counter()
        route = plan_now(grid, start_xy, goal_xy, t_s, yaw)
        incremental.append(time.perf_counter() - started)
        previous[0] = route
        return route
    engine.plan = timed  # type: ignore[method-assign]  # this engine only, for timing
    return incremental, full


def run_benchmarks(config: Config | None = None, *, plan: BenchPlan | None = None,
                   progress: Callable[[str], object] | None = None) -> dict:
    """Run every benchmark; returns the JSON-friendly report (see benchmarks/README.md)."""
    config, plan = config or Config(), plan or BenchPlan()
    step = progress or (lambda _name: None)
    corpus = build_corpus(config, plan.corpus_s, plan.per_world, step)
    decisions = {}
    for name in planner_names():
        # a planner that maps on a grid of its own is timed on states of its own flights
        own = map_config(make_planner(name, config), config) != config.grid
        states = (build_corpus(config, plan.corpus_s, plan.per_world, step, planner=name)
                  if own else corpus)
        step(f"decide {name}")
        decisions[name] = percentiles(decision_times(states, name, config, plan.passes), 1e3)
    step("decide vfh-star, A* forced")
    forced = config.with_overrides(["planner.always_search=true"])
    depth = {}
    for n_g in DEPTHS:
        step(f"vfh-star n_g={n_g}")
        depth[str(n_g)] = percentiles(decision_times(
            corpus, "vfh-star", config.with_overrides([f"planner.n_g={n_g}"]), plan.passes), 1e3)
    step("kernels")
    kernels = kernel_times(corpus, config, plan.kernel_passes)
    step("episodes")
    episodes = episode_speeds(config, plan.episode_s)
    step("montecarlo")
    montecarlo, montecarlo_start = montecarlo_rate(config, plan)
    step("cold start")
    cold = cold_start(plan.cold_runs)
    cold_compiled = cold_start(plan.cold_runs, compiled=True)
    step("world preparation")
    prep = world_prep(plan.prep_size_m, plan.prep_tasks)
    step("world size")
    sizes = world_size(config, plan)
    step("route layer")
    route = route_layer(config, plan)
    return {
        "machine": machine_info(),
        "corpus": {"flights": list(corpus.by_world()), "states": len(corpus.states),
                   "readings": len(corpus.readings), "flight_s": plan.corpus_s},
        "decision_ms": decisions,
        "decision_forced_search_ms": {"vfh-star": percentiles(decision_times(
            corpus, "vfh-star", forced, plan.passes), 1e3)},
        "vfh_star_depth_ms": depth, **kernels,
        "episode_sim_s_per_s": {n: e["sim_s_per_s"] for n, e in episodes.items()},
        "episodes": episodes, "montecarlo_episodes_per_s": montecarlo,
        "montecarlo_start_s": montecarlo_start,
        "cold_start_s": cold, "cold_start_compiled_s": cold_compiled, "world_prep": prep,
        "world_size": sizes, "route": route,
        "ratios": {"route_full_over_incremental_mean": {
                       n: r["full_ms"]["mean"] / r["incremental_ms"]["mean"]
                       for n, r in route.items()},
                   "vfh_star_global_over_vfh_star_decision_mean":
                   decisions[ROUTE_PLANNER]["mean"] / decisions["vfh-star"]["mean"],
                   "vfh_star_speedup_vs_thesis_matlab":
                   THESIS_DECISION_S * 1e3 / decisions["vfh-star"]["median"],
                   "vfh_star_p99_share_of_5hz_budget":
                   decisions["vfh-star"]["p99"] / (ONBOARD_BUDGET_S * 1e3)},
    }


def _row(label: str, stats: dict, unit: str) -> str:
    mean = stats.get("mean", math.nan)        # results written before the mean was kept
    return (f"{label:<32} {mean:>10.3f} {stats['median']:>10.3f} {stats['p95']:>10.3f} "
            f"{stats['p99']:>10.3f}  {unit}")


def format_report(report: dict) -> str:
    """Human-readable tables of a ``run_benchmarks`` result."""
    m, c = report["machine"], report["corpus"]
    lines = [f"machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}, "
             f"NumPy {m['numpy']}",
             f"corpus: {c['states']} decision states and {c['readings']} readings from "
             f"{c['flight_s']:g} s VFH* flights on {', '.join(c['flights'])}", "",
             f"{'quantity':<32} {'mean':>10} {'median':>10} {'p95':>10} {'p99':>10}  unit"]
    for name, stats in report["decision_ms"].items():
        lines.append(_row(f"decision {name}", stats, "ms"))
    lines.append(_row("decision vfh-star, A* forced",
                      report["decision_forced_search_ms"]["vfh-star"], "ms"))
    for n_g, stats in report["vfh_star_depth_ms"].items():
        lines.append(_row(f"decision vfh-star n_g={n_g}", stats, "ms"))
    for key in ("sonar_us", "certainty_update_us", "collision_check_us"):
        lines.append(_row(key.removesuffix("_us").replace("_", " "), report[key], "µs"))
    lines += ["", f"{'episode (' + EPISODE_WORLD + ')':<32} {'sim s':>8} {'wall s':>8} "
                  f"{'sim s/s':>9}  outcome"]
    for name, e in report["episodes"].items():
        lines.append(f"{name:<32} {e['sim_s']:>8.1f} {e['wall_s']:>8.2f} "
                     f"{e['sim_s_per_s']:>9.1f}  {e['outcome']}")
    lines.append("")
    for workers, rate in report["montecarlo_episodes_per_s"].items():
        start = report.get("montecarlo_start_s", {}).get(workers)
        lines.append(f"Monte Carlo, {workers} worker(s): {rate:.2f} episodes/s"
                     + ("" if start is None else f" (after {start:.2f} s of start-up)"))
    lines.append(f"cold start (import + 2 s episode): {report['cold_start_s']:.2f} s first "
                 f"run (kernels compiled), {report['cold_start_compiled_s']:.2f} s after")
    prep = report["world_prep"]
    lines.append(f"{prep['size_m']:g} m world, load + {prep['tasks']} random tasks: "
                 f"{prep['seconds']:.2f} s, {prep['peak_gb']:.2f} GB peak")
    lines += ["", f"{'VFH* flight':<32} {'decision ms':>12} {'sim s/s':>9} {'grid cells':>11}"]
    for group, unit in (("size_m", "m square"), ("cell_m", "m cells, course-a")):
        for key, row in report["world_size"][group].items():
            lines.append(f"{key + ' ' + unit:<32} {row['decision_ms']:>12.3f} "
                         f"{row['sim_s_per_s']:>9.1f} {row['grid_cells']:>11}")
    if "route" in report:                    # results written before it was measured
        lines += ["", f"{ROUTE_PLANNER + ' route layer':<32} {'mean':>10} {'median':>10} "
                      f"{'p95':>10} {'p99':>10}  unit"]
        for name, row in report["route"].items():
            lines.append(f"{name}: {row['grid_cells']} cells, {row['plans']} plans in "
                         f"{row['sim_s']:.0f} s ({row['outcome']}), "
                         f"{row['sim_s_per_s']:.1f} sim s/s")
            for key, label in (("incremental_ms", "  plan, incremental"),
                               ("full_ms", "  plan, full (plan_route)"),
                               ("decision_ms", "  decision, in flight")):
                lines.append(_row(label, row[key], "ms"))
    r = report["ratios"]
    lines += ["", f"VFH* decision vs the thesis's 0.15 s MATLAB iteration: "
                  f"{r['vfh_star_speedup_vs_thesis_matlab']:.0f}x faster (median); p99 is "
                  f"{100 * r['vfh_star_p99_share_of_5hz_budget']:.1f} % of the 5 Hz budget"]
    return "\n".join(lines)
