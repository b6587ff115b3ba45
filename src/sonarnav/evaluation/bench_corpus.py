"""The fixed corpus of ``sonarnav bench``: decision states recorded from real flights.

A short VFH* flight on each of course-a … course-d and on a dense world of thin posts
(built here, ``posts_world``) records, at every planner decision, a copy of the certainty
grid, the vehicle state and the goal (``DecisionState``), and the sonar readings of the
flight. Planner and kernel timings are taken over that corpus, so every run of the
benchmark times the same inputs.
"""

from __future__ import annotations

import copy
import math
import statistics
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.geometry import Pose
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.planning import Observation, Planner, make_planner
from sonarnav.sim import DecisionRecord, Simulator
from sonarnav.types import Belief, Reading, VehicleState
from sonarnav.world import World, load_world
from sonarnav.world.shapes import Shape, ShapeWorld

COURSES = ("course-a", "course-b", "course-c", "course-d")
POST_RADIUS_M = 0.075     # 0.15 m posts


def percentiles(samples: Iterable[float], scale: float = 1.0) -> dict[str, float]:
    """``{"mean", "median", "p95", "p99"}`` of ``samples`` times ``scale`` (e.g. 1e3 for
    ms)."""
    values = np.asarray(list(samples), dtype=float) * scale
    if values.size == 0:
        return {"mean": math.nan, "median": math.nan, "p95": math.nan, "p99": math.nan}
    return {"mean": statistics.fmean(values), "median": float(statistics.median(values)),
            "p95": float(np.percentile(values, 95)), "p99": float(np.percentile(values, 99))}


def posts_world(size_m: float = 14.0, spacing_m: float = 1.1, seed: int = 7) -> World:
    """A dense forest of 0.15 m posts on a jittered lattice (start and goal corners kept
    free): the thin-obstacle case the sonar finds hardest."""
    rng = np.random.default_rng(seed)
    shapes = []
    for gx in np.arange(spacing_m, size_m - spacing_m / 2, spacing_m):
        for gy in np.arange(spacing_m, size_m - spacing_m / 2, spacing_m):
            x, y = gx + rng.uniform(-0.3, 0.3), gy + rng.uniform(-0.3, 0.3)
            if min(detmath.hypot(x - 1, y - 1),
                   detmath.hypot(x - size_m + 1, y - size_m + 1)) < 1.2:
                continue
            shapes.append(Shape("circle", {"center": [x, y], "radius": POST_RADIUS_M}))
    return ShapeWorld("bench-posts", "map", "dense 0.15 m posts", (0.0, 0.0, size_m, size_m),
                      0.05, Pose(1.0, 1.0, math.pi / 4), (size_m - 1.0, size_m - 1.0),
                      tuple(shapes)).build()


def square_world(size_m: float, resolution_m: float = 0.1) -> World:
    """A ``size_m`` square with a few block obstacles on the diagonal, start and goal in
    opposite corners."""
    shapes = []
    for frac in (0.3, 0.5, 0.7):
        c = frac * size_m
        shapes.append(Shape("rect", {"min": [c - 0.6, c + 0.8], "max": [c + 0.6, c + 2.0]}))
        shapes.append(Shape("rect", {"min": [c + 0.8, c - 0.6], "max": [c + 2.0, c + 0.6]}))
    return ShapeWorld(f"square-{size_m:g}m", "map", "", (0.0, 0.0, size_m, size_m),
                      resolution_m, Pose(1.0, 1.0, math.pi / 4), (size_m - 1.0, size_m - 1.0),
                      tuple(shapes)).build()


@dataclass(frozen=True)
class DecisionState:
    """What a planner saw at one recorded decision (its grid is a private copy)."""

    world: str
    grid: CertaintyGrid
    state: VehicleState
    goal: tuple[float, float]
    t_s: float

    def observation(self, config: Config) -> Observation:
        """The observation of this decision, with a fresh copy of the state: what a state
        computes once and keeps (its pose) is then computed in every timed decision, as
        in flight."""
        sim = config.sim
        return Observation(self.grid, replace(self.state), self.goal, self.t_s,
                           sim.planner_period_s, sim.goal_tolerance_m)


@dataclass
class _CorpusRecorder:
    """Keeps a grid copy and the state at every decision, and every reading."""

    world: str
    goal: tuple[float, float]
    states: list[DecisionState] = field(default_factory=list)
    readings: list[Reading] = field(default_factory=list)
    _state: VehicleState | None = None
    _grid: CertaintyGrid | None = None

    def on_tick(self, tick: int, t_s: float, state: VehicleState, belief: Belief,
                grid: CertaintyGrid) -> None:
        self._state, self._grid = belief.state, grid   # what the planner sees

    def on_reading(self, reading: Reading) -> None:
        self.readings.append(reading)

    def on_decision(self, record: DecisionRecord) -> None:
        if self._grid is None or self._state is None:
            return
        self.states.append(DecisionState(self.world, copy.deepcopy(self._grid),
                                         self._state, self.goal, record.t_s))

    def close(self, outcome: str) -> None:
        """Nothing to release."""


@dataclass
class Corpus:
    """Decision states and readings of the recorded flights, and their worlds."""

    worlds: dict[str, World]
    states: list[DecisionState]
    readings: list[tuple[str, Reading]]

    def by_world(self) -> dict[str, list[DecisionState]]:
        """The states grouped by flight, in flight order."""
        groups: dict[str, list[DecisionState]] = {}
        for s in self.states:
            groups.setdefault(s.world, []).append(s)
        return groups


def warm(world: World) -> World:
    """Build the world's lazy caches (clearance, sonar surface) so a timed flight does not
    pay for them."""
    if world.start is not None:
        world.clearance(world.start.x, world.start.y)
    _ = world.surface
    return world


def fly(world: World, planner: str | Planner, config: Config, seed: int, seconds: float,
        recorders=(), *, start: Pose | None = None,
        goal: tuple[float, float] | None = None) -> Simulator:
    """Fly ``planner`` (a name, or a planner made with ``config``) in ``world`` for at
    most ``seconds`` (simulated), from the world's start to its goal unless given; the
    finished simulator (``decision_times``, ``t_s``) is returned."""
    cfg = config.with_overrides([f"sim.time_limit_s={seconds}"])
    flyer = make_planner(planner, cfg) if isinstance(planner, str) else planner
    sim = Simulator(world, flyer, cfg, recorders=list(recorders))
    sim.reset(np.random.default_rng(seed), start, goal)
    while sim.step() is None:
        pass
    return sim


def build_corpus(config: Config, seconds: float, per_world: int,
                 step: Callable[[str], object] = lambda _n: None,
                 planner: str = "vfh-star") -> Corpus:
    """``planner`` flights (VFH*'s by default) of ``seconds`` on the four courses and the
    posts world, on the map that planner flies with; up to ``per_world`` evenly spaced
    decision states of each are kept."""
    worlds = {name: load_world(name) for name in COURSES}
    dense = posts_world()
    worlds[dense.name] = dense
    states: list[DecisionState] = []
    readings: list[tuple[str, Reading]] = []
    for name, world in worlds.items():
        step(f"corpus {name}" + ("" if planner == "vfh-star" else f" ({planner})"))
        assert world.goal is not None
        recorder = _CorpusRecorder(name, world.goal)
        fly(world, planner, config, 0, seconds, [recorder])
        picks = np.unique(np.linspace(0, len(recorder.states) - 1, per_world).astype(int))
        states += [recorder.states[i] for i in picks]
        every = max(1, len(recorder.readings) // (4 * per_world))
        readings += [(name, r) for r in recorder.readings[::every]]
    return Corpus(worlds, states, readings)
