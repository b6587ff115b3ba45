"""Recovery from a stall, for ``vfh-star-global`` (not in the thesis), in the spirit of
nav2's recovery behaviours: when the vehicle has not moved ``recovery.stall_m`` for
``recovery.stall_s`` (the follower holding at 0 m/s beside smeared clutter, every sector
blocked, the map unchanged) while commanding less than ``STALL_SPEED`` all that time
(a vehicle creeping through a gap is not stalled), it runs, in order and each bounded
in time:

1. **back up** along its own flown trace (space it has flown through is free), point
   by point, for ``recovery.backup_m`` of trace: it turns towards the next point in place
   and flies only when its nose points within ``TURN_FIRST`` of it (it flies along its
   nose), at most ``route.narrow_speed_mps``, braked by what its map holds within the
   vehicle radius plus ``route.narrow_buffer_m`` of the line (``recovery.backup_s`` at
   most);
2. **turn in place** for ``recovery.spin_s``, so that the panning sonar sweeps the place
   from a new angle and carving can clear cells the beams' arcs smeared;
3. **mark the place tried**: every cell within ``recovery.tried_m`` of where it stalled
   gets ``recovery.tried_visits`` visits (each costing ``route.visit_cost`` on a path through
   it), and the route is replanned, so that a detour is taken if there is one and the
   gap is tried again, from the other side of its smear, if there is not.

``Recovery.command`` gives the command while a recovery runs (None otherwise) and says
when a replan is due; ``count`` is the recoveries of the episode.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sonarnav import detmath
from sonarnav.config import check_ranges, param, register_group
from sonarnav.geometry import angle_diff
from sonarnav.planning.base import Observation
from sonarnav.planning.histogram import ActiveWindow
from sonarnav.planning.motion import LOOK_STEP, braking_speed
from sonarnav.types import Command

BACKUP, TURN = "back-up", "turn"
TRACE_STEP_M = 0.1     # the flown trace keeps a point each time the vehicle moved this far
ARRIVED_M = 0.1        # a trace point is passed within this
TURN_FIRST = math.radians(15.0)   # flying only with the nose this near the next point
STALL_SPEED = 0.05     # m/s: commanding less than this is holding still


@register_group("recovery", stored_default=False)
@dataclass(frozen=True)
class RecoveryConfig:
    """Recovery from a stall (module docstring) for ``vfh-star-global``. Not used by the
    thesis's planners; ``stall_s = 0`` switches it off (the planner as it was before)."""

    stall_s: float = param(8.0, "s", "not moved stall_m, commanding < 0.05 m/s, for this "
                           "long: recover (back up, turn, mark the place tried; 0: never)",
                           0, 600)
    stall_m: float = param(0.3, "m", "moving this far from where it was restarts the stall "
                           "clock", 0.01, 10)
    backup_m: float = param(1.0, "m", "back up this far along the flown trace", 0, 20)
    backup_s: float = param(8.0, "s", "turn round and back up for at most this long", 0, 60)
    spin_s: float = param(3.0, "s", "then turn in place this long", 0, 60)
    tried_m: float = param(0.6, "m", "then mark the cells this near the stall tried", 0, 10)
    tried_visits: float = param(30.0, "", "visits added to each tried cell (each costs "
                                "route.visit_cost on a path)", 0, 1e4)

    def __post_init__(self) -> None:
        check_ranges(self)


@dataclass
class _Stall:
    """Where and when the vehicle last moved ``recovery.stall_m`` (m, s)."""

    x: float
    y: float
    t_s: float


class Recovery:
    """The stall detector and the recovery sequence (module docstring)."""

    def __init__(self, config: RecoveryConfig, route, vehicle) -> None:
        """``config`` its own parameters; ``route`` (``RouteConfig``) gives the speed and
        the buffer of the narrow-passage follower, ``vehicle`` the radius and a_max."""
        self.config, self.route, self.vehicle = config, route, vehicle
        self.reset()

    def reset(self) -> None:
        """Forget the trace, the stall and the count."""
        self.trace: list[tuple[float, float]] = []
        self.anchor: _Stall | None = None
        self.stage = ""
        self.stage_until = 0.0
        self.targets: list[int] = []      # indices into the trace, newest first
        self.stalled_at: tuple[float, float] | None = None
        self.count = 0

    def observe(self, x: float, y: float, t_s: float, *, speed: float,
                resting: bool = False) -> None:
        """The vehicle's believed position (m) at time ``t_s`` (s) and the speed (m/s) it
        was last commanded: extends the trace (not while it backs up along it: the
        stretch backed over leaves the trace) and the stall clock (which stands still
        while the vehicle is ``resting`` on purpose, e.g. looking round)."""
        if self.stage != BACKUP and (not self.trace or detmath.hypot(
                x - self.trace[-1][0], y - self.trace[-1][1]) >= TRACE_STEP_M):
            self.trace.append((x, y))
        a = self.anchor
        if (a is None or resting or self.stage or speed >= STALL_SPEED
                or detmath.hypot(x - a.x, y - a.y) >= self.config.stall_m):
            self.anchor = _Stall(x, y, t_s)

    def stalled(self, t_s: float) -> bool:
        """True when the vehicle has not moved ``recovery.stall_m`` for ``recovery.stall_s``."""
        return (self.config.stall_s > 0 and self.anchor is not None and not self.stage
                and t_s - self.anchor.t_s >= self.config.stall_s)

    def command(self, observation: Observation, engine, table: ActiveWindow
                ) -> tuple[Command | None, bool]:
        """The recovery's command now (None when none runs) and whether the route must be
        replanned (the sequence has just ended); ``engine`` (``IncrementalRoute``) takes
        the marks of the tried place, ``table`` is the local planner's active window."""
        pose, t = observation.pose, observation.t_s
        if not self.stage and self.stalled(t):
            self.count += 1
            self.stalled_at = pose.xy
            self.targets = self._backup_targets()
            self.stage, self.stage_until = BACKUP, t + self.config.backup_s
        if self.stage == BACKUP:
            while self.targets and pose.distance_to(self.trace[self.targets[0]]) <= ARRIVED_M:
                del self.trace[self.targets.pop(0) + 1:]
            if self.targets and t < self.stage_until:
                return self._back_up(observation, table), False
            self.stage, self.stage_until = TURN, t + self.config.spin_s
        if self.stage == TURN:
            if t < self.stage_until:
                return Command(pose.yaw + LOOK_STEP, 0.0), False
            self.stage = ""
            assert self.stalled_at is not None
            engine.mark_tried(observation.grid, *self.stalled_at, self.config.tried_m,
                              self.config.tried_visits)
            self.anchor = _Stall(pose.x, pose.y, t)
            return None, True
        return None, False

    def _backup_targets(self) -> list[int]:
        """The indices of the trace points behind the vehicle, newest first, over
        ``recovery.backup_m`` of trace (all of it if it is shorter)."""
        points = np.asarray(self.trace[::-1])
        if len(points) < 2:
            return []
        along = np.concatenate([[0.0], np.cumsum(detmath.hypot_array(
            *np.diff(points, axis=0).T))])
        last = min(int(np.searchsorted(along, self.config.backup_m)), len(points) - 1)
        return [len(points) - 1 - k for k in range(1, last + 1)]

    def _back_up(self, observation: Observation, table: ActiveWindow) -> Command:
        """Towards the next trace point: turning in place until the nose is within
        ``TURN_FIRST`` of it, then at most ``route.narrow_speed_mps``·cos(heading error),
        no faster than stops short of a mapped cell within the vehicle radius plus
        ``route.narrow_buffer_m`` of the line ahead or of the nose."""
        pose, grid = observation.pose, observation.grid
        heading = pose.bearing_to(self.trace[self.targets[0]])
        error = abs(angle_diff(heading, pose.yaw))
        if error > TURN_FIRST:
            return Command(heading, 0.0)
        reach = self.vehicle.radius_m + self.route.narrow_buffer_m
        brake = braking_speed(grid, table, pose, (heading, pose.yaw), reach,
                              unknown_blocks=False, max_accel=self.vehicle.max_accel_mps2,
                              period_s=observation.period_s)
        return Command(heading, min(self.route.narrow_speed_mps * detmath.cos(error), brake))
