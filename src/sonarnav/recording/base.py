"""What a recorder is told while a vehicle flies, in the simulator or on board.

A recorder has four methods, called in this order: ``on_tick`` with each new state
(the true state where there is one, and the on-board belief), ``on_reading`` for every
sonar reading as placed on board, ``on_decision`` for every planner decision, and
``close`` when the flight has ended. The ``Simulator`` calls them at every physics tick
(``sim.recorders``: ``TraceRecorder``); the MAVLink companion at every pose it hears,
with no true state (``mavlink.companion``, ``state`` None). ``recording.mcap_recorder.McapRecorder``
writes either as an MCAP file.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from sonarnav.geometry import Pose
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.planning.base import Decision
from sonarnav.types import Belief, Reading, VehicleState


@dataclass(frozen=True)
class DecisionRecord:
    """A decision as recorded: time ``t_s`` (s), the ``pose`` it was taken at, the
    ``decision`` and the wall time ``compute_s`` (s) the planner took."""

    t_s: float
    pose: Pose
    decision: Decision
    compute_s: float


class Recorder(Protocol):
    """What the simulator (or the companion) calls while a vehicle flies."""

    def on_tick(self, tick: int, t_s: float, state: VehicleState, belief: Belief,
                grid: CertaintyGrid) -> None:
        """The true ``state`` and the on-board stack's ``belief`` (its estimated state and
        odometry-frame pose) at tick number ``tick`` (time ``t_s``, s), and the vehicle's
        map. (On board nobody knows the true state: a recorder written for both, as
        ``McapRecorder``, takes None there.)"""

    def on_reading(self, reading: Reading) -> None:
        """A sonar reading (it carries its own time)."""

    def on_decision(self, record: DecisionRecord) -> None:
        """A planner decision."""

    def close(self, outcome: str) -> None:
        """The flight has ended with ``outcome``."""
