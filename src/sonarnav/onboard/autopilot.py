"""The stack a real vehicle runs: sensor monitor → localisation → certainty grid → planner
→ speed limit. The simulator drives it with the sensors' data (``sim.Simulator``), and so
can a runtime on a companion computer: the stack sees no world and no true pose.

Per physics tick, ``on_odometry`` with the motion sensors' sample (the pose estimator
predicts); per sonar tick, ``on_measurements`` with the body-frame measurements (each
placed on the pose the vehicle believes it has at that time, screened by the monitor,
voted into the map, then handed to the estimator to correct against the map) and
``on_altitude`` with the downward sonar; per decision, ``decide`` (the planner on the
map and the estimated state, then the monitor's limits).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.geometry import Pose
from sonarnav.localization import make_estimator
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.onboard.monitor import SensorMonitor
from sonarnav.planning.base import Decision, Observation, Planner
from sonarnav.types import (
    Belief,
    Command,
    Measurement,
    OdometrySample,
    Reading,
    VehicleState,
)


@dataclass(frozen=True)
class Decided:
    """What ``Autopilot.decide`` did: the planner's ``decision``, the ``command`` sent
    (after the monitor's limits), the ``state`` it was decided on and the wall time
    ``compute_s`` (s) the planner took."""

    decision: Decision
    command: Command
    state: VehicleState
    compute_s: float


class Autopilot:
    """The on-board stack (module docstring): one planner, one map, one pose estimator
    and, with ``faults.failsafe``, the sensor monitor.

    ``reset(rng, start, goal, grid)`` before a flight; then ``on_odometry``,
    ``on_measurements``, ``on_altitude`` and ``decide`` as the sensors and the decision
    clock say. ``state`` is the estimated state, ``covariance`` its 3 × 3 covariance in
    (x, y, yaw), ``odom`` the pose in the odometry frame and ``belief`` both.
    """

    def __init__(self, planner: Planner, config: Config) -> None:
        self.planner, self.config = planner, config
        self.monitor = SensorMonitor(config) if config.faults.failsafe else None
        self.estimator = make_estimator(config)
        self.grid: CertaintyGrid | None = None
        self.goal = (0.0, 0.0)
        self.altitude_m = config.vehicle.altitude_m

    def reset(self, rng: np.random.Generator, start: VehicleState, goal, grid: CertaintyGrid,
              estimator_rng: np.random.Generator) -> None:
        """Take off at the known ``start`` for ``goal`` (m) with the empty map ``grid``:
        the planner's randomness from ``rng``, the estimator's from ``estimator_rng``."""
        self.grid = grid
        self.goal = (float(goal[0]), float(goal[1]))
        self.planner.reset(rng)
        self.estimator.reset(estimator_rng, start)
        self.odom = Pose(start.x, start.y, start.yaw)
        if self.monitor is not None:
            self.monitor.reset()
        self.altitude_m = start.altitude

    @property
    def state(self) -> VehicleState:
        """The vehicle's state as the stack believes it (the estimator's)."""
        return self.estimator.state

    @property
    def belief(self) -> Belief:
        """The estimated state with the pose in the ``odom`` frame (``Belief``)."""
        return Belief(self.estimator.state, self.odom)

    @property
    def covariance(self) -> np.ndarray:
        """3 × 3 covariance of the estimated (x, y, yaw) (m², rad²)."""
        return self.estimator.covariance

    @property
    def alternate(self) -> bool:
        """Whether the horizontal sonars must fire one after the other (the monitor found
        cross-talk)."""
        return self.monitor is not None and self.monitor.alternate

    def on_odometry(self, sample: OdometrySample) -> None:
        """The motion sensors' sample of the last tick: the estimator predicts, and the
        ``odom`` pose integrates it as measured (midpoint rule, nothing corrected; with
        the known pose's fix, the fix: the map and odom frames coincide)."""
        self.estimator.predict(sample)
        if sample.fix is not None:
            self.odom = sample.fix.pose
            return
        o, dt = self.odom, sample.dt_s
        dyaw = sample.yaw_rate * dt
        mid = o.yaw + 0.5 * dyaw
        c, s = detmath.cos(mid), detmath.sin(mid)
        self.odom = Pose(o.x + (sample.forward_mps * c - sample.left_mps * s) * dt,
                         o.y + (sample.forward_mps * s + sample.left_mps * c) * dt,
                         math.pi - (math.pi - (o.yaw + dyaw)) % (2.0 * math.pi))

    def on_measurements(self, measurements: Sequence[Measurement],
                        t_s: float) -> tuple[list[Reading], list[Reading]]:
        """A sonar tick's measurements: returns ``(readings, used)``, all of them placed
        on the estimated pose and those the monitor let reach the map."""
        assert self.grid is not None, "reset() first"
        pose = self.state.pose
        readings = [m.placed(pose) for m in measurements]
        used = (readings if self.monitor is None
                else self.monitor.filter(readings, pose, self.grid, t_s))
        for reading in used:
            self.grid.update(reading)
        self.estimator.correct(used, self.grid)
        return readings, used

    def on_altitude(self, measured_m: float, t_s: float) -> bool:
        """The downward sonar's reading (m, nan = none); True if the altitude loop may use
        it (a silent sonar leaves it its last value)."""
        usable = (math.isfinite(measured_m) if self.monitor is None
                  else self.monitor.altitude_ok(measured_m, t_s))
        if usable:
            self.altitude_m = measured_m
            self.estimator.hold_altitude(measured_m)
        return usable

    def decide(self, t_s: float) -> Decided:
        """One decision at time ``t_s`` (s) on the map and the estimated state."""
        assert self.grid is not None, "reset() first"
        sim = self.config.sim
        state = self.state
        observation = Observation(self.grid, state, self.goal, t_s, sim.planner_period_s,
                                  sim.goal_tolerance_m)
        started = time.perf_counter()
        decision = self.planner.decide(observation)
        elapsed = time.perf_counter() - started
        command = (decision.command if self.monitor is None else
                   self.monitor.limit(decision.command, state, t_s, sim.planner_period_s))
        return Decided(decision, command, state, elapsed)
