"""What every VFH-family planner (VFH, VFH+, VFH*) shares: the decision skeleton.

Each decision: the subclass's ``_plan`` (histograms, candidates, choice), then the
command — the chosen direction at ``nominal_speed``, limited so the vehicle can still
stop short of what it has mapped (``motion.stopping_speed``) and slow enough near the
goal that the goal never lies inside a turning circle (``motion.goal_reach_speed``) — or
the trapped manoeuvre of §4.2 (``EscapeTurn``) when nothing is free. The ``Decision``
carries a ``HistogramRecord`` of everything the inspection figures draw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sonarnav.config import Config
from sonarnav.geometry import (
    Pose,
    angle_diff,
    fractional_sector,
    sector_angle,
    wrap_angle,
)
from sonarnav.planning.base import Decision, Observation
from sonarnav.planning.histogram import ActiveWindow, Thresholds, thresholds
from sonarnav.planning.motion import (
    STOPPED_MPS,
    brake_reach_m,
    heading_tolerance,
    limited_speed,
)
from sonarnav.planning.records import HistogramRecord, Plan
from sonarnav.types import Command


def target_sector(pose: Pose, goal, n_sectors: int) -> float:
    """k_t: the direction from ``pose`` to ``goal`` as a float sector index in [0, K)."""
    return fractional_sector(pose.bearing_to(goal), n_sectors)


@dataclass(frozen=True, eq=False)
class Context:
    """One decision's inputs as the planner sees them: the observation, the window
    tables, the speed it plans with (m/s) and k_{d,n−1}, the previous direction (sector)."""

    observation: Observation
    table: ActiveWindow
    speed: float
    previous: float
    thresholds: Thresholds

    @property
    def pose(self) -> Pose:
        return self.observation.pose

    @property
    def goal(self) -> tuple[float, float]:
        return self.observation.goal


class EscapeTurn:
    """The trapped manoeuvre of §4.2: full stop, then a 180° yaw in place.

    ``start(yaw, max_decisions)`` fixes the hold heading (the current yaw) and the turn
    heading yaw + π. ``command(yaw, speed)`` brakes on the hold heading until the vehicle
    is stopped (``motion.STOPPED_MPS``) — turning while still moving would fly an arc —
    then yaws in place; it returns None once the vehicle points within ``tolerance`` of
    the turn heading (``motion.heading_tolerance``), or after ``max_decisions``
    decisions.
    """

    def __init__(self, tolerance: float) -> None:
        self.tolerance = tolerance
        self.reset()

    def reset(self) -> None:
        self.hold: float | None = None
        self.heading: float | None = None
        self.remaining = 0

    def start(self, yaw: float, max_decisions: int) -> None:
        self.hold = yaw
        self.heading = wrap_angle(yaw + math.pi)
        self.remaining = max_decisions

    def command(self, yaw: float, speed: float) -> Command | None:
        if self.heading is None:
            return None
        if self.remaining <= 0:
            self.reset()
            return None
        self.remaining -= 1
        if self.hold is not None and speed > STOPPED_MPS:
            return Command(heading=self.hold, speed=0.0)
        self.hold = None
        if abs(angle_diff(yaw, self.heading)) <= self.tolerance:
            self.reset()
            return None
        return Command(heading=self.heading, speed=0.0)


class HistogramPlanner:
    """Shared skeleton of the VFH family; subclasses implement ``_plan(context)``.

    The brake (``planner.brake_limit``) keeps the body radius plus half a cell diagonal
    from the centres of occupied cells and (``planner.brake_unknown``) of cells not yet
    declared free (``CertaintyGrid.undeclared_window``): the thesis lets the vehicle
    plan through unexplored space, cells starting just below the threshold (§3.2), but
    a vehicle that needs v·T + v²/2a to stop must not outrun its sonars round a corner.
    The thesis's simulated vehicle changed speed at will; ours has an acceleration
    limit. The wider r_obs margin is the
    histogram's job (eq. 4.9), so the two never disagree into a hover in a direction the
    histogram calls free. Near the goal the speed keeps the goal outside the turning
    circles (at full speed a goal within 2·r_t = 2.9 m, off to one side, could only be
    orbited, never reached).

    The speed it plans with (for r_t, the brake and the trapped manoeuvre) is the
    vehicle's measured forward speed from the observation.

    State between decisions: the manoeuvre and the previous commanded direction;
    ``reset`` clears it.
    """

    name = "histogram"

    def __init__(self, config: Config) -> None:
        self.config = config
        self.r_obs = config.r_obs_m                                          # eq. 4.8
        self._escape = EscapeTurn(heading_tolerance(config.planner.n_sectors))
        self._table: ActiveWindow | None = None
        self._thresholds: tuple[float, Thresholds] | None = None
        self._previous_heading: float | None = None

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Forget the manoeuvre and the previous direction (the VFH family draws no
        random numbers, so ``rng`` is unused)."""
        self._escape.reset()
        self._previous_heading = None

    def active_window(self, resolution: float) -> ActiveWindow:
        """The ``ActiveWindow`` tables for this parameter set and cell size (cached)."""
        p = self.config.planner
        if self._table is None or not self._table.matches(p.window_cells, p.n_sectors,
                                                          resolution, self.r_obs):
            self._table = ActiveWindow.cached(p.window_cells, p.n_sectors, resolution,
                                              self.r_obs)
        return self._table

    def thresholds(self, period_s: float) -> Thresholds:
        """The histogram thresholds for decisions every ``period_s`` (s), cached."""
        if self._thresholds is None or self._thresholds[0] != period_s:
            self._thresholds = (period_s, thresholds(self.config, period_s))
        return self._thresholds[1]

    def previous_sector(self, pose: Pose) -> float:
        """k_{d,n−1}: the last commanded direction as a sector (the yaw before any)."""
        heading = pose.yaw if self._previous_heading is None else self._previous_heading
        return fractional_sector(heading, self.config.planner.n_sectors)

    def _plan(self, context: Context) -> Plan:
        raise NotImplementedError

    def _speed(self, context: Context, heading: float) -> float:
        """``motion.limited_speed`` towards ``heading``: the brake keeps the body radius
        plus half a cell diagonal, or plus r_buffer if that is less, from the line along
        the heading (and with ``planner.brake_travel`` along the nose)."""
        v, p, pose = self.config.vehicle, self.config.planner, context.pose
        reach = brake_reach_m(v.radius_m, context.observation.grid.geometry.resolution,
                              p.r_buffer_m)
        along = (heading, pose.yaw) if p.brake_travel else (heading,)
        return limited_speed(self.config, context.observation, context.table, heading, reach,
                             along)

    def _escape_decisions(self, period_s: float) -> int:
        """Decisions the trapped manoeuvre may take: braking from v_max plus a 180° yaw,
        plus two."""
        return math.ceil(self.config.vehicle.stop_and_yaw_s(math.pi) / period_s) + 2

    def decide(self, observation: Observation) -> Decision:
        """Build the histograms, choose a direction and command it (or stop and turn)."""
        pose, period = observation.pose, observation.period_s
        table = self.active_window(observation.grid.geometry.resolution)
        speed = observation.state.speed
        context = Context(observation, table, speed, self.previous_sector(pose),
                          self.thresholds(period))
        plan = self._plan(context)
        trapped = False
        command = self._escape.command(pose.yaw, speed)
        escaping = command is not None
        if not escaping and plan.chosen is None:
            trapped = True
            self._escape.start(pose.yaw, self._escape_decisions(period))
            command = self._escape.command(pose.yaw, speed)
        direction = None
        if command is None:
            direction = float(sector_angle(plan.chosen, self.config.planner.n_sectors))
            command = Command(heading=direction, speed=self._speed(context, direction))
        self._previous_heading = command.heading
        record = HistogramRecord(
            pose=pose, goal=(float(observation.goal[0]), float(observation.goal[1])),
            resolution=table.resolution, r_obs=self.r_obs, speed=speed, escaping=escaping,
            chosen_sector=None if (escaping or trapped) else plan.chosen,
            candidates=plan.candidates, histograms=plan.histograms, search=plan.search)
        return Decision(command=command, direction=direction, trapped=trapped,
                        searched=plan.search is not None, record=record)
