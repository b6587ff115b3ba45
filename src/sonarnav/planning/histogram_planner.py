"""What every VFH-family planner (VFH, VFH+, VFH*) shares: the decision skeleton.

Each decision: the subclass's ``_plan`` (histograms, candidates, choice), then the
command — the chosen direction at ``nominal_speed``, limited so the vehicle can still
stop short of what it has mapped (``stopping_speed``) and slow enough near the goal that
the goal never lies inside a turning circle (``goal_reach_speed``) — or the trapped
manoeuvre of §4.2 (``EscapeTurn``) when nothing is free. The ``Decision`` carries a
``HistogramRecord`` of everything the inspection figures draw.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.geometry import (
    Pose,
    angle_diff,
    fractional_sector,
    sector_angle,
    sector_width,
    wrap_angle,
)
from sonarnav.planning.base import Decision, Observation, nominal_speed
from sonarnav.planning.clearance import window_free_distance
from sonarnav.planning.histogram import (
    ActiveWindow,
    Thresholds,
    thresholds,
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


def stopping_speed(distance: float, max_accel: float, reaction_s: float) -> float:
    """Highest speed (m/s) from which the vehicle stops within ``distance`` (m).

    Flying on for ``reaction_s`` (one planner period) and then braking at ``max_accel``:
    v·T + v²/(2a) = D, so v = a·(√(T² + 2D/a) − T); 0 for D ≤ 0, inf for D = inf.
    """
    if distance <= 0:
        return 0.0
    if math.isinf(distance):
        return math.inf
    return max_accel * (math.sqrt(reaction_s * reaction_s + 2 * distance / max_accel)
                        - reaction_s)


def goal_reach_speed(distance: float, bearing_error: float, max_yaw_rate: float) -> float:
    """Highest speed (m/s) at which a goal ``distance`` (m) away stays reachable.

    Flying at v the vehicle turns on circles of radius r_t = v / ω_max (as in 4.14–4.17);
    a point at distance d and bearing error e (rad, off the nose) lies inside one of
    them — the vehicle would orbit it — when d < 2·r_t·|sin e| (the chord of the circle
    through the vehicle). Keeping the goal outside gives v ≤ ω_max·d / (2·|sin e|);
    inf when the goal is straight ahead or behind (sin e = 0).
    """
    s = abs(detmath.sin(bearing_error))
    if s == 0.0:
        return math.inf
    return max_yaw_rate * max(distance, 0.0) / (2.0 * s)


class EscapeTurn:
    """The trapped manoeuvre of §4.2: full stop, then a 180° yaw in place.

    ``start(yaw, max_decisions)`` fixes the hold heading (the current yaw) and the turn
    heading yaw + π. ``command(yaw, speed)`` brakes on the hold heading until the vehicle
    is (nearly) stopped — turning while still moving would fly an arc — then yaws in
    place; it returns None once the vehicle points within ``tolerance`` of the turn
    heading, or after ``max_decisions`` decisions.
    """

    STOPPED_MPS = 0.05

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
        if self.hold is not None and speed > self.STOPPED_MPS:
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
        self._escape = EscapeTurn(0.5 * sector_width(config.planner.n_sectors))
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
        v, p = self.config.vehicle, self.config.planner
        pose, grid = context.pose, context.observation.grid
        speed = nominal_speed(heading, pose.yaw, self.config)
        if p.goal_approach_limit:
            speed = min(speed, goal_reach_speed(pose.distance_to(context.goal),
                                                angle_diff(pose.bearing_to(context.goal),
                                                           pose.yaw),
                                                v.max_yaw_rate))
        if p.brake_limit:
            # the vehicle may plan through unexplored space (§3.2) but must be able to
            # stop before it: with brake_unknown, cells not yet declared free count too.
            # A cell blocks the way when its centre is within the vehicle radius plus half
            # a cell diagonal of the line, or plus r_buffer if that is less (the buffer
            # the planner keeps anyway: a narrow door stays passable with a small one)
            reach = v.radius_m + min(grid.geometry.resolution / math.sqrt(2.0), p.r_buffer_m)
            ahead = window_free_distance(grid, context.table, pose, heading, reach,
                                         unknown_blocks=p.brake_unknown)
            if p.brake_travel:    # still flying along the nose until the turn is made
                ahead = min(ahead, window_free_distance(grid, context.table, pose, pose.yaw,
                                                        reach, unknown_blocks=p.brake_unknown))
            speed = min(speed, stopping_speed(ahead, v.max_accel_mps2,
                                              context.observation.period_s))
        return speed

    def _escape_decisions(self, period_s: float) -> int:
        """Decisions the trapped manoeuvre may take: braking from v_max plus a 180° yaw,
        plus two."""
        v = self.config.vehicle
        manoeuvre_s = v.max_speed_mps / v.max_accel_mps2 + math.pi / v.max_yaw_rate
        return math.ceil(manoeuvre_s / period_s) + 2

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
