"""The steppable multi-rate simulation: ``Simulator.reset`` then ``Simulator.step``.

One ``step`` is one physics tick of ``sim.physics_dt_s``: every ``sonar.period_s`` the
forward and panning sonars read and the certainty grid votes, and the downward sonar
feeds the altitude loop; every ``sim.planner_period_s`` (5 Hz) the planner decides; the
vehicle then moves and the end conditions (``sim.conditions``) are checked — collision,
goal reached, no progress (trapped), time limit. Both periods must be whole numbers of
physics ticks (``Config`` refuses others). Recorders (``sim.recorders``) are told of every
tick, reading and decision.

Only the simulator sees the truth: the world, the true state and the true ranges. The
vehicle's side is the on-board stack (``onboard.Autopilot``): it gets the sonars'
body-frame measurements and the motion sensors' odometry (``sensing.odometry``), places
the readings on the pose it believes it has, maps, localises and plans. With
``localization.method = truth`` (the default, as in the thesis) a perfect positioning
system hands it the true state with every odometry sample, and the flight is bit for bit
the thesis's known-pose flight. Collisions, the goal and the other end conditions are
judged on the true state.

Randomness (sonar noise, gusts) comes only from the ``rng`` given to ``reset``; the
planner, the faults, the pose estimator and the odometry get their own generators spawned
from it in that order, so the same seed gives the same episode, bit for bit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config, whole_ticks
from sonarnav.geometry import Pose
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.onboard.autopilot import Autopilot
from sonarnav.planning.base import Planner, map_config
from sonarnav.recording.base import DecisionRecord, Recorder
from sonarnav.sensing.faults import FaultySonarArray, sonar_array
from sonarnav.sensing.odometry import Odometry
from sonarnav.sim.conditions import EndCondition, Failsafe, Tick, standard_conditions
from sonarnav.sim.episode import Episode, EpisodeStats, PoseError
from sonarnav.sim.recorders import MAX_TRACE_BYTES, TraceRecorder, trace_bytes
from sonarnav.types import Command, OdometrySample, VehicleState
from sonarnav.vehicle.quadrotor import step_altitude, step_planar


class EpisodeError(ValueError):
    """A start or goal that cannot be flown (outside the map or inside an obstacle)."""


def check_task(world, start: Pose, goal, radius_m: float) -> None:
    """Raise ``EpisodeError`` unless ``start`` and ``goal`` are on the map and free for the
    vehicle: the clearance (m) at each must exceed the body radius ``radius_m`` (m)."""
    x_min, y_min, x_max, y_max = world.bounds
    for what, (x, y) in (("start", start.xy), ("goal", goal)):
        if not (x_min <= x <= x_max and y_min <= y <= y_max):
            raise EpisodeError(
                f"{what} ({x:.2f}, {y:.2f}) is outside the map of world {world.name!r}: "
                f"x in [{x_min:.2f}, {x_max:.2f}], y in [{y_min:.2f}, {y_max:.2f}]")
        clearance = float(world.clearance(x, y))
        if clearance <= radius_m:
            raise EpisodeError(
                f"{what} ({x:.2f}, {y:.2f}) is inside or touching an obstacle or the map's "
                f"edge in world {world.name!r}: clearance {clearance:.2f} m, the vehicle "
                f"needs > {radius_m:.2f} m")


class Simulator:
    """One vehicle, one planner, one world; an episode at a time.

    ``reset(rng, start, goal)`` starts an episode (hovering at ``start``); each ``step()``
    advances one physics tick and returns the outcome once the episode has ended (None
    before). ``episode()`` gives the result. ``conditions`` replace the standard end
    conditions; ``recorders`` are told of everything that happens. ``autopilot`` replaces
    the on-board stack built from ``planner`` (anything with ``Autopilot``'s methods;
    ``mavlink.vehicle`` hands it one that sends what it is given over MAVLink).
    """

    def __init__(self, world, planner: Planner, config: Config, *,
                 recorders: Sequence[Recorder] = (),
                 conditions: Sequence[EndCondition] | None = None,
                 autopilot: Autopilot | None = None) -> None:
        self.world, self.planner, self.config = world, planner, config
        self.recorders = list(recorders)
        # another on-board stack may stand in (one behind a MAVLink link: sonarnav.mavlink)
        self.autopilot = autopilot if autopilot is not None else Autopilot(planner, config)
        self.conditions = (list(conditions) if conditions is not None
                           else standard_conditions(world, config))
        if self.autopilot.monitor is not None and conditions is None:
            self.conditions.append(Failsafe(self.autopilot.monitor))
        self.known_pose = config.localization.method == "truth"
        self.odometry = Odometry(config.odometry)
        dt = config.sim.physics_dt_s
        self.sonar_every = whole_ticks(config.sonar.period_s, dt, "sonar.period_s")
        self.plan_every = whole_ticks(config.sim.planner_period_s, dt, "sim.planner_period_s")
        self.sonars = sonar_array(config)
        self.outcome: str | None = None
        self._started = False

    def reset(self, rng: np.random.Generator, start: Pose | None = None,
              goal=None) -> None:
        """Start an episode; ``start``/``goal`` default to the world's own."""
        start = start if start is not None else self.world.start
        goal = goal if goal is not None else self.world.goal
        if start is None or goal is None:
            raise EpisodeError(f"world {self.world.name!r} has no built-in start/goal; "
                               "give both")
        self.goal = (float(goal[0]), float(goal[1]))
        vehicle = self.config.vehicle
        check_task(self.world, start, self.goal, vehicle.radius_m)
        self.rng = rng
        self.start = start
        # the map covers the area the mission is flown in (thesis §3.1: "the approximate
        # size of the environment is estimated"), empty
        self.grid = CertaintyGrid.for_world(self.world, self.config,
                                            map_config(self.planner, self.config))
        planner_rng = rng.spawn(1)[0]
        if isinstance(self.sonars, FaultySonarArray):   # faults draw from their own stream
            self.sonars.reset(rng.spawn(1)[0])
        estimator_rng, odometry_rng = rng.spawn(2)
        self.state = VehicleState(start.x, start.y, start.yaw, 0.0, vehicle.altitude_m)
        self.autopilot.reset(planner_rng, self.state, self.goal, self.grid, estimator_rng)
        self.odometry.reset(odometry_rng)
        self.measured_altitude = vehicle.altitude_m
        self.command = Command(heading=start.yaw, speed=0.0)
        self.tick = 0
        self.outcome = None
        self.path_length_m = 0.0
        self.min_clearance_m = float(self.world.clearance(start.x, start.y)) - vehicle.radius_m
        self.decision_times: list[float] = []
        self.searches = self.trapped_count = self.recoveries = 0
        self.error_sum2, self.error_max, self.error_count = 0.0, 0.0, 0
        for condition in self.conditions:
            condition.reset(self.state, self.goal)
        self._started = True

    @property
    def t_s(self) -> float:
        """Simulated time (s)."""
        return self.tick * self.config.sim.physics_dt_s

    def step(self) -> str | None:
        """One physics tick; the outcome if the episode ended with it, else None."""
        if not self._started:
            raise RuntimeError("no episode yet: call reset(rng, start, goal) first")
        if self.outcome is not None:
            raise RuntimeError("the episode has ended; call reset() first")
        t, dt = self.t_s, self.config.sim.physics_dt_s
        belief = self.autopilot.belief
        self._pose_error(belief.state)
        for recorder in self.recorders:
            recorder.on_tick(self.tick, t, self.state, belief, self.grid)
        if self.tick % self.sonar_every == 0:
            self._sense(t)
        self._control(t)
        before = self.state
        altitude = step_altitude(before.altitude, self.measured_altitude, dt,
                                 self.config.vehicle, self.rng)
        self.state = step_planar(before, self.command, dt, self.config.vehicle, altitude)
        self.tick += 1
        self.autopilot.on_odometry(self._odometry(before, self.state, self.t_s, dt))
        step_m = detmath.hypot(self.state.x - before.x, self.state.y - before.y)
        self.path_length_m += step_m
        clearance = (float(self.world.clearance(self.state.x, self.state.y))
                     - self.config.vehicle.radius_m)
        tick = Tick(self.tick, self.t_s, before, self.state, step_m, clearance, self.goal)
        for condition in self.conditions:
            if condition.check(tick):
                self.outcome = condition.outcome
                break
        # a collision touched: the least clearance of the swept step was 0
        self.min_clearance_m = min(self.min_clearance_m,
                                   0.0 if self.outcome == "collision" else clearance)
        if self.outcome is not None:
            self._finish()
        return self.outcome

    def _pose_error(self, estimate: VehicleState) -> None:
        """Count the distance (m) from the true to the estimated position of this tick."""
        if self.known_pose:
            return
        error = detmath.hypot(estimate.x - self.state.x, estimate.y - self.state.y)
        self.error_sum2 += error * error
        self.error_max = max(self.error_max, error)
        self.error_count += 1

    def _odometry(self, before: VehicleState, after: VehicleState, t: float,
                  dt: float) -> OdometrySample:
        """What the motion sensors report of the tick from ``before`` to ``after``: with
        the known pose, the perfect positioning system's fix alone."""
        if self.known_pose:
            return OdometrySample(t, dt, after.speed, 0.0, after.yaw_rate, fix=after)
        return self.odometry.sample(before, after, t, dt)

    def _sense(self, t: float) -> None:
        measurements = self.sonars.measure(self.world, self.state.pose, t, self.rng)
        readings, _ = self.autopilot.on_measurements(measurements, t)
        self.sonars.alternate = self.autopilot.alternate
        for reading in readings:
            for recorder in self.recorders:
                recorder.on_reading(reading)
        measured = self.sonars.read_altitude(self.state.altitude, self.rng)
        if self.autopilot.on_altitude(measured, t):
            # a silent downward sonar leaves the altitude loop its last value
            self.measured_altitude = measured

    def _control(self, t: float) -> None:
        """The command of this tick: the stack decides every ``sim.planner_period_s``."""
        if self.tick % self.plan_every == 0:
            self._decide(t)

    def _decide(self, t: float) -> None:
        decided = self.autopilot.decide(t)
        decision = decided.decision
        self.decision_times.append(decided.compute_s)
        self.searches += bool(decision.searched)
        self.trapped_count += bool(decision.trapped)
        self.recoveries += bool(decision.recovery)
        self.command = decided.command
        record = DecisionRecord(t, decided.state.pose, decision, decided.compute_s)
        for recorder in self.recorders:
            recorder.on_decision(record)

    def _finish(self) -> None:
        for recorder in self.recorders:
            recorder.on_tick(self.tick, self.t_s, self.state, self.autopilot.belief, self.grid)
        for recorder in self.recorders:
            recorder.close(self.outcome or "error")

    def episode(self) -> Episode:
        """The episode's statistics and final map (no trace: see ``TraceRecorder``)."""
        if self.outcome is None:
            raise RuntimeError("the episode has not ended yet")
        times = np.array(self.decision_times) if self.decision_times else np.zeros(1)
        error = self._pose_error_summary()
        stats = EpisodeStats(
            outcome=self.outcome, time_s=self.t_s, path_length_m=self.path_length_m,
            steps=len(self.decision_times), min_clearance_m=max(self.min_clearance_m, 0.0),
            decision_time_mean_s=float(times.mean()),
            decision_time_p95_s=float(np.percentile(times, 95)),
            searches=self.searches, trapped_count=self.trapped_count,
            ate_rmse_m=error.ate_rmse_m, pose_error_final_m=error.final_m,
            pose_error_max_m=error.max_m, recoveries=self.recoveries)
        return Episode(stats, self.grid, final=self.state.pose)

    def _pose_error_summary(self) -> PoseError:
        """The pose error over every tick's start and the end of the flight."""
        if self.error_count == 0:
            return PoseError()
        estimate = self.autopilot.state
        final = detmath.hypot(estimate.x - self.state.x, estimate.y - self.state.y)
        return PoseError(math.sqrt((self.error_sum2 + final * final) / (self.error_count + 1)),
                         final, max(self.error_max, final))


def run_episode(world, planner: Planner, config: Config, rng: np.random.Generator, *,
                start: Pose | None = None, goal=None, record: bool = True,
                progress: Callable[[float], None] | None = None,
                recorders: Sequence[Recorder] = ()) -> Episode:
    """Fly one episode of ``planner`` in ``world`` from ``start`` to ``goal``.

    ``start``/``goal`` default to the world's own; ``rng`` is the only source of
    randomness; ``record`` keeps a full ``Trace`` (poses every tick, readings, decisions,
    map snapshots every ``sim.snapshot_interval_s``); ``progress`` is called with the
    simulated time (s) about once per simulated second; ``recorders`` (e.g. an
    ``McapRecorder``) are told of the episode as well. Recorders only watch: the flight
    is the same with or without them.
    """
    simulator = Simulator(world, planner, config, recorders=recorders)
    simulator.reset(rng, start, goal)
    recorder = None
    if record:
        expected = trace_bytes(config, simulator.grid.counts.size)
        if expected > MAX_TRACE_BYTES:
            raise EpisodeError(
                f"recording this flight could keep {expected / 2**20:,.0f} MiB in memory, at "
                f"most {MAX_TRACE_BYTES / 2**20:,.0f} MiB are accepted: shorten "
                "sim.time_limit_s or lengthen sim.snapshot_interval_s")
        dt = config.sim.physics_dt_s
        recorder = TraceRecorder(world, simulator.start, simulator.goal,
                                 config.vehicle.altitude_m,
                                 max(1, round(config.sim.snapshot_interval_s / dt)))
        simulator.recorders.append(recorder)
    report_every = max(1, round(1.0 / config.sim.physics_dt_s))
    while simulator.step() is None:
        if progress is not None and simulator.tick % report_every == 0:
            progress(simulator.t_s)
    episode = simulator.episode()
    if recorder is None:
        return episode
    return Episode(episode.stats, episode.grid, recorder.trace, episode.final)
