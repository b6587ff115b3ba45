"""Micro and macro benchmarks behind ``sonarnav bench`` (medians and ratios).

Targets, from the thesis (§5.3): one VFH* decision took 0.15 s in MATLAB (6.4 Hz) and the
on-board goal is 5 Hz (0.2 s per decision). A Monte Carlo sweep of thousands of episodes
on a laptop needs episodes that run many times faster than real time.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sonarnav.config import Config
from sonarnav.planning import Observation, make_planner, planner_names
from sonarnav.sensing.sonar import Beam, nearest_echo
from sonarnav.sim import Episode, run_episode
from sonarnav.types import Reading, VehicleState
from sonarnav.world import World, load_world

THESIS_DECISION_S = 0.15      # one VFH* iteration in MATLAB, thesis §5.3
ONBOARD_BUDGET_S = 0.2        # 5 Hz on-board target, thesis §5.3


@dataclass(frozen=True)
class Measurement:
    """Median (and spread) of repeated timings of one operation."""

    name: str
    median_s: float
    p90_s: float
    repeats: int
    note: str = ""

    def as_dict(self) -> dict:
        return {"name": self.name, "median_s": self.median_s, "p90_s": self.p90_s,
                "repeats": self.repeats, "note": self.note}


def measure(name: str, fn: Callable[[], object], repeats: int, note: str = "") -> Measurement:
    """Time ``fn`` ``repeats`` times (after one warm-up call)."""
    fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    times.sort()
    p90 = times[min(len(times) - 1, math.ceil(0.9 * len(times)) - 1)]
    return Measurement(name, statistics.median(times), p90, repeats, note)


def _mapped_state(world_name: str, config: Config, seconds: float,
                  seed: int) -> tuple[World, Episode, list[VehicleState]]:
    """Fly VFH* for ``seconds`` to build a realistic certainty map; return the world, the
    episode and the vehicle states at its decisions."""
    world = load_world(world_name)
    cfg = config.with_overrides([f"sim.time_limit_s={seconds}"])
    episode = run_episode(world, make_planner("vfh-star", cfg), cfg,
                          np.random.default_rng(seed), record=True)
    if episode.trace is None:  # run_episode records a trace when asked to (record=True)
        raise RuntimeError("run_episode(record=True) returned no trace")
    trace = episode.trace
    ticks = np.searchsorted(trace.t, [d.t_s for d in trace.decisions])
    states = [VehicleState(trace.x[i], trace.y[i], trace.yaw[i], trace.speed[i])
              for i in ticks]
    return world, episode, states


def _episode_speeds(config: Config, step: Callable[[str], object]) -> dict[str, dict]:
    """One whole episode of every planner on the perpendicular wall: outcome, simulated
    and wall time (s) and their ratio."""
    episodes = {}
    for name in planner_names():
        step(f"episode {name}")
        scenario = load_world("perpendicular-wall")
        started = time.perf_counter()
        ep = run_episode(scenario, make_planner(name, config), config,
                         np.random.default_rng(1), record=False)
        wall = time.perf_counter() - started
        episodes[name] = {"world": scenario.name, "outcome": ep.outcome,
                          "sim_time_s": ep.time_s, "wall_time_s": wall,
                          "real_time_factor": ep.time_s / wall if wall > 0 else math.inf}
    return episodes


def run_benchmarks(repeats: int = 20, config: Config | None = None,
                   progress: Callable[[str], object] | None = None) -> dict:
    """Run every benchmark; returns a JSON-friendly dict of medians and ratios."""
    config = config or Config()
    step = progress or (lambda _name: None)
    results: list[Measurement] = []

    world, episode, states = _mapped_state("long-wall", config, 20.0, seed=0)
    grid = episode.grid
    beam = Beam.from_config(config.sonar)
    pose = states[len(states) // 2].pose
    reading = Reading(t_s=0.0, sonar="forward", x=pose.x, y=pose.y, heading=pose.yaw,
                      range_m=5.5, true_range_m=5.5)
    step("sensing")
    results.append(measure("certainty update, 5.5 m return",
                           lambda: grid.update(reading), repeats * 10))
    results.append(measure("nearest echo in the beam",
                           lambda: nearest_echo(world.surface, pose.x, pose.y,
                                                pose.yaw, beam), repeats * 10))
    goal = world.goal
    if goal is None:
        raise ValueError(f"benchmark world {world.name!r} has no default goal")
    sample = states[:: max(1, len(states) // repeats)][:repeats]
    sim = config.sim
    for name in planner_names():
        step(f"decide {name}")
        planner = make_planner(name, config.with_overrides(["planner.always_search=true"])
                               if name == "vfh-star" else config)
        planner.reset(np.random.default_rng(0))
        index = iter(range(10**9))

        def decide(planner=planner, index=index):
            state = sample[next(index) % len(sample)]
            planner.decide(Observation(grid, state, goal, 0.0, sim.planner_period_s,
                                       sim.goal_tolerance_m))

        note = "A* forced on every decision" if name == "vfh-star" else ""
        results.append(measure(f"decide {name}", decide, max(repeats, len(sample)), note))

    episodes = _episode_speeds(config, step)
    by_name = {m.name: m for m in results}
    star = by_name.get("decide vfh-star")
    ratios = {}
    if star is not None:
        ratios = {
            "vfh_star_speedup_vs_thesis_matlab": THESIS_DECISION_S / star.median_s,
            "vfh_star_share_of_5hz_budget": star.median_s / ONBOARD_BUDGET_S,
        }
    return {"measurements": [m.as_dict() for m in results], "episodes": episodes,
            "ratios": ratios}


def format_report(report: dict) -> str:
    """Human-readable table of a ``run_benchmarks`` result."""
    lines = [f"{'operation':<34} {'median':>10} {'p90':>10}  repeats  note"]
    for m in report["measurements"]:
        lines.append(f"{m['name']:<34} {_fmt(m['median_s']):>10} {_fmt(m['p90_s']):>10}  "
                     f"{m['repeats']:>7}  {m['note']}")
    lines.append("")
    lines.append(f"{'episode (perpendicular-wall)':<34} {'sim s':>8} {'wall s':>8} "
                 f"{'x real time':>12}  outcome")
    for name, e in report["episodes"].items():
        lines.append(f"{name:<34} {e['sim_time_s']:>8.1f} {e['wall_time_s']:>8.2f} "
                     f"{e['real_time_factor']:>12.1f}  {e['outcome']}")
    if report["ratios"]:
        r = report["ratios"]
        lines.append("")
        lines.append(f"VFH* decision vs the thesis's 0.15 s MATLAB iteration: "
                     f"{r['vfh_star_speedup_vs_thesis_matlab']:.0f}x faster; "
                     f"{100 * r['vfh_star_share_of_5hz_budget']:.1f} % of the 5 Hz budget")
    return "\n".join(lines)


def _fmt(seconds: float) -> str:
    if seconds < 1e-3:
        return f"{seconds * 1e6:.0f} µs"
    if seconds < 1:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.2f} s"
