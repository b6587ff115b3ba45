"""Recorders of a simulated episode (the interface: ``recording.base.Recorder``).

The ``Simulator`` calls ``on_tick`` before each physics tick and once more with the
final state (the true state and the on-board belief), ``on_reading`` for every sonar
reading as placed on board, ``on_decision`` for every planner decision, and ``close``
when the episode has ended. ``TraceRecorder`` keeps everything in memory as a ``Trace``;
``recording.mcap_recorder.McapRecorder`` (MCAP files for Foxglove) and
``plotting.animation.FlightAnimator`` (GIF, MP4) follow the same interface. Plotting
reads a ``Trace`` after the fact.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sonarnav.geometry import Pose
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.recording.base import DecisionRecord
from sonarnav.types import Belief, Reading, VehicleState


@dataclass(frozen=True)
class Snapshot:
    """A copy of the certainty grid's ``counts`` at time ``t_s`` (s)."""

    t_s: float
    counts: np.ndarray


@dataclass
class Trace:
    """Everything needed to draw a flight afterwards.

    Arrays are sampled every physics tick: ``t`` (s), ``x``, ``y`` (m), ``yaw`` (rad),
    ``speed`` (m/s), ``yaw_rate`` (rad/s), ``altitude`` and ``altitude_error`` (m, true
    minus held altitude) of the true state, and ``est_x``, ``est_y`` (m), ``est_yaw``
    (rad) of the on-board estimate (equal to the truth with ``localization.method =
    truth``).
    ``readings`` are every sonar reading, ``decisions`` every ``DecisionRecord``,
    ``snapshots`` copies of the certainty grid (``Snapshot``).
    """

    world: object
    start: Pose
    goal: tuple[float, float]
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    speed: np.ndarray
    yaw_rate: np.ndarray
    altitude: np.ndarray
    altitude_error: np.ndarray
    est_x: np.ndarray
    est_y: np.ndarray
    est_yaw: np.ndarray
    readings: list[Reading] = field(default_factory=list)
    decisions: list[DecisionRecord] = field(default_factory=list)
    snapshots: list[Snapshot] = field(default_factory=list)


MAX_TRACE_BYTES = 1 << 30   # an in-memory Trace may be expected to grow to 1 GiB at most
# rough sizes of what a Trace keeps (bytes): a tick's sample, a reading, a decision record
_TICK_BYTES, _READING_BYTES, _DECISION_BYTES = 275, 250, 6000


def trace_bytes(config, grid_cells: int) -> int:
    """Upper estimate (bytes) of the ``Trace`` of a flight that runs to
    ``sim.time_limit_s`` with a certainty grid of ``grid_cells`` cells (one byte each)."""
    sim = config.sim
    ticks = sim.time_limit_s / sim.physics_dt_s
    readings = 2 * sim.time_limit_s / config.sonar.period_s
    decisions = sim.time_limit_s / sim.planner_period_s
    snapshots = sim.time_limit_s / max(sim.snapshot_interval_s, sim.physics_dt_s) + 2
    return int(ticks * _TICK_BYTES + readings * _READING_BYTES
               + decisions * _DECISION_BYTES + snapshots * grid_cells)


class TraceRecorder:
    """Keeps the whole episode in memory; ``trace`` is the ``Trace`` once closed.

    The certainty grid is copied every ``snapshot_every`` ticks and at the end.
    """

    COLUMNS = ("t", "x", "y", "yaw", "speed", "yaw_rate", "altitude", "altitude_error",
               "est_x", "est_y", "est_yaw")

    def __init__(self, world, start: Pose, goal: tuple[float, float], held_altitude_m: float,
                 snapshot_every: int) -> None:
        self.world, self.start, self.goal = world, start, goal
        self.held_altitude_m = held_altitude_m
        self.snapshot_every = snapshot_every
        self.samples: list[tuple[float, ...]] = []
        self.readings: list[Reading] = []
        self.decisions: list[DecisionRecord] = []
        self.snapshots: list[Snapshot] = []
        self.trace: Trace | None = None
        self._last: tuple[int, float, CertaintyGrid] | None = None

    def on_tick(self, tick: int, t_s: float, state: VehicleState, belief: Belief,
                grid: CertaintyGrid) -> None:
        if tick % self.snapshot_every == 0:
            self.snapshots.append(Snapshot(t_s, grid.counts.copy()))
        self.samples.append((t_s, state.x, state.y, state.yaw, state.speed, state.yaw_rate,
                             state.altitude, state.altitude - self.held_altitude_m,
                             belief.state.x, belief.state.y, belief.state.yaw))
        self._last = (tick, t_s, grid)

    def on_reading(self, reading: Reading) -> None:
        self.readings.append(reading)

    def on_decision(self, record: DecisionRecord) -> None:
        self.decisions.append(record)

    def close(self, outcome: str) -> None:
        """Build the ``Trace``; the final map is snapshotted unless it just was."""
        if self._last is not None:
            tick, t_s, grid = self._last
            if tick % self.snapshot_every != 0:
                self.snapshots.append(Snapshot(t_s, grid.counts.copy()))
        columns = dict(zip(self.COLUMNS, np.array(self.samples, dtype=float).reshape(
            -1, len(self.COLUMNS)).T, strict=True))
        self.trace = Trace(world=self.world, start=self.start, goal=self.goal, **columns,
                           readings=self.readings, decisions=self.decisions,
                           snapshots=self.snapshots)
