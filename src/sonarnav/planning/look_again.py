"""VFH* that looks again before it gives up: ``vfh-star-look``.

The thesis's VFH* (``vfh-star``, unchanged) answers a window with no free sector by the
trapped manoeuvre of §4.2: full stop and a 180° yaw. Among door jambs and posts the cells
that close the window have often been seen from one place only, smeared by the 30° beam;
seen from elsewhere they shrink (most of all with ``grid.model=carving``, whose arcs are
cut by the free space other beams see). This planner is VFH* until VFH* finds no free
sector; then, instead of the 180° yaw:

1. *look*: stop and yaw a full turn in place (three 120° steps), so that the panning sonar
   sweeps every direction from here; then VFH* again;
2. *probe*: trapped again within ``LOOK_RADIUS_M`` of a place it has looked from, it
   flies ``PROBE_M`` at ``PROBE_SPEED_MPS`` along the direction, of 72, that is free in
   its map for that far plus ``PROBE_MARGIN_M`` (occupied and not-yet-declared cells
   block, as they do while it flies: it stops short of them; it turns to the direction
   in place before it moves) and ends farthest
   from the places it has looked from (ties: nearest the goal bearing), then looks again;
3. after ``MAX_LOOKS`` looks in an episode, or with no direction free for a probe, the
   thesis's trapped manoeuvre runs as in ``vfh-star``.

Every decision of a manoeuvre has ``direction`` None and a ``LookRecord``; the decision on
which VFH* found no free sector has ``trapped`` True, as in ``vfh-star``. The constants are
module constants, not configuration keys (yet).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.geometry import angle_diff, wrap_angle
from sonarnav.planning.base import Decision, Observation
from sonarnav.planning.clearance import window_free_distance
from sonarnav.planning.motion import (
    LOOK_STEP,
    STOPPED_MPS,
    brake_reach_m,
    heading_tolerance,
)
from sonarnav.planning.registry import register
from sonarnav.planning.vfh_star import VFHStarPlanner
from sonarnav.types import Command

LOOK_RADIUS_M = 0.5      # trapped this close to a place looked from: probe, not look
PROBE_M = 0.6            # length of a probing move (m)
PROBE_SPEED_MPS = 0.4    # speed of a probing move (m/s)
PROBE_MARGIN_M = 0.15    # a probe stops this far (plus two decisions of flight) before a
#                          cell that is occupied or not yet declared free
MAX_LOOKS = 4            # looks per episode before the thesis's trapped manoeuvre


@dataclass(frozen=True)
class LookRecord:
    """One decision of the look-again manoeuvre: ``phase`` ("stop", "spin" or "probe"),
    the commanded heading (rad) and the places (m) looked from so far."""

    phase: str
    heading: float
    looks: tuple[tuple[float, float], ...]


@register("vfh-star-look", aliases=("vfh*-look",))
class LookAgainPlanner(VFHStarPlanner):
    """VFH* that, with no free sector, yaws a full turn and makes small probing moves to
    see the cells that box it in from new places, before the thesis's 180° yaw."""

    def __init__(self, config: Config) -> None:
        super().__init__(config)
        self._clear_manoeuvre()

    def _clear_manoeuvre(self) -> None:
        self._phase: str | None = None
        self._looks: list[tuple[float, float]] = []
        self._targets: list[float] = []
        self._probe_heading = 0.0
        self._probe_from = (0.0, 0.0)
        self._remaining = 0

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Forget the manoeuvre, the places looked from and VFH*'s state."""
        super().reset(rng)
        self._clear_manoeuvre()

    def decide(self, observation: Observation) -> Decision:
        if self._phase is not None:
            command = self._manoeuvre(observation)
            if command is not None:
                return self._decision(command)
        decision = super().decide(observation)
        if not decision.trapped or len(self._looks) >= MAX_LOOKS:
            return decision
        pose = observation.pose
        near = any(detmath.hypot(pose.x - x, pose.y - y) < LOOK_RADIUS_M
                   for x, y in self._looks)
        if near and not self._start_probe(observation):
            return decision                      # nowhere to probe: the thesis's turn
        if not near:
            self._start_spin(pose.yaw, observation.period_s)
        self._escape.reset()                     # the look replaces the 180° yaw
        command = self._manoeuvre(observation)
        if command is None:
            return decision
        return Decision(command=command, direction=None, trapped=True,
                        searched=decision.searched, record=self._record(command))

    # ---------------------------------------------------------------- the manoeuvre

    def _start_spin(self, yaw: float, period_s: float) -> None:
        """Stop, then yaw a full turn in ``LOOK_STEP`` steps, in at most the decisions
        (every ``period_s``, s) that braking from v_max and the turn take, plus six."""
        self._phase = "stop"
        self._targets = [wrap_angle(yaw + k * LOOK_STEP) for k in (1, 2, 3)]
        seconds = self.config.vehicle.stop_and_yaw_s(2.0 * math.pi)
        self._remaining = math.ceil(seconds / period_s) + 6

    def _start_probe(self, observation: Observation) -> bool:
        """Choose the probing direction (module docstring, step 2); False if none."""
        pose, grid = observation.pose, observation.grid
        table = self.active_window(grid.geometry.resolution)
        reach = brake_reach_m(self.config.vehicle.radius_m, grid.geometry.resolution)
        n = self.config.planner.n_sectors
        goal_bearing = pose.bearing_to(observation.goal)
        best: tuple[float, float, float] | None = None
        for k in range(n):
            heading = wrap_angle(2.0 * math.pi * k / n)
            free = window_free_distance(grid, table, pose, heading, reach,
                                        unknown_blocks=True)
            if free < PROBE_M + PROBE_MARGIN_M:
                continue
            end = (pose.x + PROBE_M * detmath.cos(heading), pose.y + PROBE_M * detmath.sin(heading))
            novelty = min(detmath.hypot(end[0] - x, end[1] - y) for x, y in self._looks)
            score = (round(novelty, 6), -abs(angle_diff(heading, goal_bearing)), heading)
            if best is None or score > best:
                best = score
        if best is None:
            return False
        self._phase = "probe"
        self._probe_heading = best[2]
        self._probe_from = (pose.x, pose.y)
        self._remaining = math.ceil(PROBE_M / PROBE_SPEED_MPS / observation.period_s) + 10
        return True

    def _manoeuvre(self, observation: Observation) -> Command | None:
        """The command of the manoeuvre now, or None once it is over."""
        pose, speed = observation.pose, observation.state.speed
        self._remaining -= 1
        if self._remaining < 0:
            self._phase = None
            return None
        if self._phase == "stop":
            if speed > STOPPED_MPS:
                return Command(heading=pose.yaw, speed=0.0)
            self._phase = "spin"
            self._looks.append((pose.x, pose.y))
        if self._phase == "spin":
            tolerance = heading_tolerance(self.config.planner.n_sectors)
            while self._targets and abs(angle_diff(pose.yaw, self._targets[0])) <= tolerance:
                self._targets.pop(0)
            if not self._targets:
                self._phase = None
                return None
            return Command(heading=self._targets[0], speed=0.0)
        if self._phase == "probe":
            gone = detmath.hypot(pose.x - self._probe_from[0], pose.y - self._probe_from[1])
            grid = observation.grid
            reach = brake_reach_m(self.config.vehicle.radius_m, grid.geometry.resolution)
            ahead = window_free_distance(grid, self.active_window(grid.geometry.resolution),
                                         pose, self._probe_heading, reach,
                                         unknown_blocks=True)
            stop_at = PROBE_MARGIN_M + 2.0 * PROBE_SPEED_MPS * observation.period_s
            if gone >= PROBE_M or ahead < stop_at:
                self._start_spin(pose.yaw, observation.period_s)
                return self._manoeuvre(observation)
            tolerance = heading_tolerance(self.config.planner.n_sectors)
            if abs(angle_diff(pose.yaw, self._probe_heading)) > tolerance:
                return Command(heading=self._probe_heading, speed=0.0)   # turn first
            return Command(heading=self._probe_heading, speed=PROBE_SPEED_MPS)
        self._phase = None
        return None

    def _record(self, command: Command) -> LookRecord:
        return LookRecord(self._phase or "", command.heading, tuple(self._looks))

    def _decision(self, command: Command) -> Decision:
        self._previous_heading = command.heading
        return Decision(command=command, direction=None, record=self._record(command))
