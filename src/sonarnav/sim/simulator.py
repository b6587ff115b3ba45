"""The multi-rate simulation loop, its end conditions and the recorded ``Trace``.

One tick of ``sim.physics_dt_s`` moves the vehicle and checks the swept disc against the
truth; every ``sonar.period_s`` the forward and panning sonars read and the certainty grid
votes, and the downward sonar feeds the altitude loop; every ``sim.planner_period_s``
(5 Hz) the planner decides. An episode ends when the vehicle reaches the goal, touches an
obstacle, makes no progress for ``sim.trapped_time_s`` (trapped) or runs out of time.

Randomness (sonar noise, gusts) comes only from the ``rng`` passed in, so the same seed
gives the same episode, bit for bit.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sonarnav.config import Config
from sonarnav.geometry import Pose
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.planning.base import Command, Decision, Planner
from sonarnav.sensing.sonar import Reading, SonarArray
from sonarnav.vehicle.quadrotor import VehicleState, step_altitude, step_planar

OUTCOMES = ("reached", "collision", "timeout", "trapped", "error")


class EpisodeError(ValueError):
    """A start or goal that cannot be flown (outside the map or inside an obstacle)."""


@dataclass
class Trace:
    """Everything needed to draw a flight afterwards.

    Arrays are sampled every physics tick: ``t`` (s), ``x``, ``y`` (m), ``yaw`` (rad),
    ``speed`` (m/s), ``altitude`` and ``altitude_error`` (m, true minus held altitude).
    ``readings`` are every sonar reading, ``decisions`` are ``(t_s, pose, Decision)``,
    ``snapshots`` are ``(t_s, counts)`` copies of the certainty grid.
    """

    world: object
    start: Pose
    goal: tuple[float, float]
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    speed: np.ndarray
    altitude: np.ndarray
    altitude_error: np.ndarray
    readings: list[Reading] = field(default_factory=list)
    decisions: list[tuple[float, Pose, Decision]] = field(default_factory=list)
    snapshots: list[tuple[float, np.ndarray]] = field(default_factory=list)


@dataclass
class Episode:
    """Outcome and statistics of one flight (``trace`` is None unless recorded)."""

    outcome: str
    time_s: float
    path_length_m: float
    steps: int
    min_clearance_m: float
    decision_time_mean_s: float
    decision_time_p95_s: float
    searches: int
    trapped_count: int
    grid: CertaintyGrid
    trace: Trace | None = None

    @property
    def reached(self) -> bool:
        return self.outcome == "reached"

    @property
    def collided(self) -> bool:
        return self.outcome == "collision"

    def summary(self) -> dict:
        """JSON-friendly statistics (no arrays)."""
        return {
            "outcome": self.outcome, "reached": self.reached, "collided": self.collided,
            "time_s": round(self.time_s, 3), "path_length_m": round(self.path_length_m, 3),
            "steps": self.steps, "min_clearance_m": round(self.min_clearance_m, 3),
            "decision_time_mean_s": self.decision_time_mean_s,
            "decision_time_p95_s": self.decision_time_p95_s,
            "searches": self.searches, "trapped_count": self.trapped_count,
        }


def check_task(world, start: Pose, goal, radius_m: float) -> None:
    """Raise ``EpisodeError`` unless ``start`` is free for the vehicle and ``goal`` on the map."""
    x_min, y_min, x_max, y_max = world.bounds
    for what, (x, y) in (("start", start.xy), ("goal", goal)):
        if not (x_min <= x <= x_max and y_min <= y <= y_max):
            raise EpisodeError(
                f"{what} ({x:.2f}, {y:.2f}) is outside the map of world {world.name!r}: "
                f"x in [{x_min:.2f}, {x_max:.2f}], y in [{y_min:.2f}, {y_max:.2f}]")
    clearance = float(world.clearance(*start.xy))
    if clearance <= radius_m:
        raise EpisodeError(
            f"start ({start.x:.2f}, {start.y:.2f}) is inside or touching an obstacle of world "
            f"{world.name!r}: clearance {clearance:.2f} m, the vehicle needs > {radius_m:.2f} m")


def _ticks(period_s: float, dt_s: float) -> int:
    return max(1, round(period_s / dt_s))


def run_episode(world, planner: Planner, config: Config, rng: np.random.Generator, *,
                start: Pose | None = None, goal=None, record: bool = True,
                progress: Callable[[float], None] | None = None) -> Episode:
    """Fly one episode of ``planner`` in ``world`` from ``start`` to ``goal``.

    Parameters
    ----------
    world : World
        Ground truth; its own ``start`` and ``goal`` are used unless given.
    planner : Planner
        Reset at the start; asked for a decision every ``sim.planner_period_s``.
    config : Config
        Vehicle, sonar, grid and loop parameters.
    rng : numpy.random.Generator
        The only source of randomness (sonar noise, spurious returns, gusts).
    record : bool
        Keep a full ``Trace`` (poses every tick, readings, decisions, map snapshots).
    progress : callable, optional
        Called with the simulated time (s) after each planner decision.
    """
    start = start if start is not None else world.start
    goal = goal if goal is not None else world.goal
    if start is None or goal is None:
        raise EpisodeError(f"world {world.name!r} has no built-in start/goal; give both")
    goal = (float(goal[0]), float(goal[1]))
    vehicle, sim = config.vehicle, config.sim
    check_task(world, start, goal, vehicle.radius_m)

    grid = CertaintyGrid.for_world(world, config)
    sonars = SonarArray(config.sonar)
    planner.reset()
    dt = sim.physics_dt_s
    sonar_every = _ticks(config.sonar.period_s, dt)
    plan_every = _ticks(sim.planner_period_s, dt)
    snap_every = _ticks(sim.snapshot_interval_s, dt)
    max_ticks = math.ceil(sim.time_limit_s / dt)
    trapped_ticks = math.ceil(sim.trapped_time_s / dt)

    state = VehicleState(start.x, start.y, start.yaw, 0.0, vehicle.altitude_m)
    measured_altitude = vehicle.altitude_m
    command = Command(heading=start.yaw, speed=0.0)
    samples: list[tuple[float, ...]] = []
    readings: list[Reading] = []
    decisions: list[tuple[float, Pose, Decision]] = []
    snapshots: list[tuple[float, np.ndarray]] = []
    decision_times: list[float] = []
    searches = trapped_count = 0
    path_length = 0.0
    min_clearance = float(world.clearance(state.x, state.y)) - vehicle.radius_m
    best_distance = math.hypot(goal[0] - state.x, goal[1] - state.y)
    last_progress_tick = 0
    outcome = "timeout"

    tick = 0
    while tick < max_ticks:
        t = tick * dt
        pose = state.pose
        if tick % sonar_every == 0:
            new = sonars.read(world, pose, t, rng)
            for reading in new:
                grid.update(reading)
            measured_altitude = sonars.read_altitude(state.altitude, rng)
            if record:
                readings.extend(new)
        if tick % plan_every == 0:
            started = time.perf_counter()
            decision = planner.decide(grid, pose, goal)
            elapsed = time.perf_counter() - started
            decision.compute_s = elapsed
            decision_times.append(elapsed)
            searches += bool(decision.searched)
            trapped_count += bool(decision.trapped)
            command = decision.command
            if record:
                decisions.append((t, pose, decision))
            if progress is not None:
                progress(t)
        if record:
            if tick % snap_every == 0:
                snapshots.append((t, grid.counts.copy()))
            samples.append((t, state.x, state.y, state.yaw, state.speed, state.altitude,
                            state.altitude - vehicle.altitude_m))

        new_state = step_planar(state, command, dt, vehicle)
        altitude = step_altitude(state.altitude, measured_altitude, dt, vehicle, rng)
        new_state = VehicleState(new_state.x, new_state.y, new_state.yaw, new_state.speed,
                                 altitude)
        tick += 1
        p0, p1 = (state.x, state.y), (new_state.x, new_state.y)
        step = math.hypot(p1[0] - p0[0], p1[1] - p0[1])
        path_length += step
        state = new_state
        clearance = float(world.clearance(*p1)) - vehicle.radius_m
        # clearance is 1-Lipschitz: every point of the step lies within `step` of p1, so
        # the swept disc can only touch an obstacle when clearance(p1) - radius <= step
        if clearance <= step and world.collides(p0, p1, vehicle.radius_m):
            outcome = "collision"
            break
        min_clearance = min(min_clearance, clearance)
        distance = math.hypot(goal[0] - state.x, goal[1] - state.y)
        if distance <= sim.goal_tolerance_m:
            outcome = "reached"
            break
        if distance < best_distance - sim.progress_m:
            best_distance = distance
            last_progress_tick = tick
        elif tick - last_progress_tick >= trapped_ticks:
            outcome = "trapped"
            break

    trace = None
    if record:
        samples.append((tick * dt, state.x, state.y, state.yaw, state.speed, state.altitude,
                        state.altitude - vehicle.altitude_m))
        snapshots.append((tick * dt, grid.counts.copy()))
        columns = np.array(samples, dtype=float).T
        trace = Trace(world, start, goal, *columns, readings=readings, decisions=decisions,
                      snapshots=snapshots)
    times = np.array(decision_times) if decision_times else np.zeros(1)
    return Episode(
        outcome=outcome, time_s=tick * dt, path_length_m=path_length,
        steps=len(decision_times), min_clearance_m=max(min_clearance, 0.0),
        decision_time_mean_s=float(times.mean()),
        decision_time_p95_s=float(np.percentile(times, 95)),
        searches=searches, trapped_count=trapped_count, grid=grid, trace=trace,
    )
