"""Vector Field Histogram (VFH), thesis §4.1, and what every VFH-family planner shares.

Algorithm at a glance (VFH)
---------------------------
1. Active window of ``w_s × w_s`` certainty counts around the vehicle; cell magnitudes
   m = c*²·(a − b·d²) from the cells at or above the occupancy threshold (4.4).
2. Polar obstacle density h_k = Σ m over the cells in sector k (4.5).
3. Smoothing h'_k (4.6), circular over the K sectors.
4. One threshold: sector k is blocked where h'_k > ``planner.vfh_threshold``.
5. Openings → candidates: centre of a narrow opening; near each border of a wide one
   (≥ s_max sectors) and the target direction if it lies inside.
6. Choose the candidate least deviating from the target direction, Δ(c, k_t) (4.21);
   fly towards it at ``cruise_speed`` (no faster than lets the vehicle stop short of
   the first obstacle ahead, nor than keeps the goal outside its turning circles)
   until the next decision (5 Hz).
7. No candidate (every sector blocked): full stop, then a 180° yaw in place (§4.2),
   held until the turn is done; then carry on.

``HistogramPlanner`` holds the parts VFH, VFH+ and VFH* share: the cached
``ActiveWindow`` tables, the speed estimate and limit, the stop-and-turn manoeuvre and
the assembly of a ``Decision``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from sonarnav.config import Config
from sonarnav.geometry import (
    Pose,
    angle_diff,
    sector_angle,
    sector_delta,
    sector_width,
    wrap_angle,
)
from sonarnav.planning.base import Command, Decision, cruise_speed
from sonarnav.planning.histogram import (
    ActiveWindow,
    candidate_directions,
    cell_magnitudes,
    free_distance,
    obstacle_offsets,
    polar_density,
    smoothed_density,
    thresholds,
)


def target_sector(pose: Pose, goal, n_sectors: int) -> float:
    """k_t: the direction from ``pose`` to ``goal`` as a float sector index in [0, K)."""
    return float(np.mod(pose.bearing_to(goal) / sector_width(n_sectors), n_sectors))


@dataclass
class Plan:
    """What a planner's histogram step found: the chosen sector (None = trapped), the
    candidates with their costs, whether a look-ahead ran, and details to inspect."""

    chosen: float | None
    candidates: list[tuple[float, float]]
    details: dict[str, Any] = field(default_factory=dict)
    searched: bool = False


def stopping_speed(distance: float, max_accel: float, reaction_s: float) -> float:
    """Highest speed (m/s) from which the vehicle stops within ``distance`` (m).

    Flying on for ``reaction_s`` (one planner period) and then braking at ``max_accel``:
    v·T + v²/(2a) = D, so v = a·(√(T² + 2D/a) − T); 0 for D ≤ 0, inf for D = inf.
    """
    if distance <= 0:
        return 0.0
    if math.isinf(distance):
        return math.inf
    return max_accel * (math.sqrt(reaction_s**2 + 2 * distance / max_accel) - reaction_s)


def goal_reach_speed(distance: float, bearing_error: float, max_yaw_rate: float) -> float:
    """Highest speed (m/s) at which a goal ``distance`` (m) away stays reachable.

    Flying at v the vehicle turns on circles of radius r_t = v / ω_max (as in 4.14–4.17);
    a point at distance d and bearing error e (rad, off the nose) lies inside one of
    them — the vehicle would orbit it — when d < 2·r_t·|sin e| (the chord of the circle
    through the vehicle). Keeping the goal outside gives v ≤ ω_max·d / (2·|sin e|);
    inf when the goal is straight ahead or behind (sin e = 0).
    """
    s = abs(math.sin(bearing_error))
    if s == 0.0:
        return math.inf
    return max_yaw_rate * max(distance, 0.0) / (2.0 * s)


class EscapeTurn:
    """The trapped manoeuvre of §4.2: full stop, then a 180° yaw in place.

    ``start(yaw)`` fixes the hold heading (the current yaw) and the turn heading
    yaw + π. ``command(yaw, speed)`` brakes on the hold heading until the vehicle is
    (nearly) stopped — turning while still moving would fly an arc — then yaws in place;
    it returns None once the vehicle points within ``tolerance`` of the turn heading, or
    after ``max_decisions`` decisions (braking from v_max plus a 180° turn, plus two).
    """

    STOPPED_MPS = 0.05

    def __init__(self, tolerance: float, max_decisions: int) -> None:
        self.tolerance = tolerance
        self.max_decisions = max_decisions
        self.reset()

    def reset(self) -> None:
        self.hold: float | None = None
        self.heading: float | None = None
        self.remaining = 0

    def start(self, yaw: float) -> None:
        self.hold = yaw
        self.heading = wrap_angle(yaw + math.pi)
        self.remaining = self.max_decisions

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
    """Shared skeleton of the VFH family; subclasses implement ``_plan``.

    Each decision: the subclass's ``_plan`` (histograms, candidates, choice); then the
    command — the chosen direction at ``cruise_speed``, limited (``planner.brake_limit``)
    so the vehicle can still stop before its body could touch a mapped obstacle ahead
    (``stopping_speed``; the thesis's simulated vehicle changed speed at will, ours has an
    acceleration limit), and slow enough near the goal that it does not lie inside a
    turning circle (``goal_reach_speed``: at full speed a goal within 2·r_t = 2.9 m,
    off to one side, could only be orbited, never reached); or the stop-and-turn
    manoeuvre when nothing is free. The brake keeps the body radius plus half a cell
    diagonal from the centres of occupied cells and (``planner.brake_unknown``) of cells
    not yet declared free: the thesis lets the vehicle plan through unexplored space,
    cells starting just below the threshold (§3.2), but a vehicle that needs v·T + v²/2a
    to stop must not outrun its sonars round a corner. The wider r_obs margin is the
    histogram's job (eq. 4.9), so the two never disagree into a hover in a direction the
    histogram calls free.

    State between decisions: the manoeuvre, the previous commanded direction and the
    previous pose (speed estimate); ``reset`` clears it.
    """

    name = "histogram"

    def __init__(self, config: Config) -> None:
        self.config = config
        p, v = config.planner, config.vehicle
        self.r_obs = v.radius_m + p.r_buffer_m                              # eq. 4.8
        manoeuvre_s = v.max_speed_mps / v.max_accel_mps2 + math.pi / v.max_yaw_rate
        self._escape = EscapeTurn(0.5 * sector_width(p.n_sectors),
                                  math.ceil(manoeuvre_s / config.sim.planner_period_s) + 2)
        self._table: ActiveWindow | None = None
        self._previous_heading: float | None = None
        self._last_pose: Pose | None = None

    def reset(self) -> None:
        """Forget the manoeuvre, the previous direction and the previous pose."""
        self._escape.reset()
        self._previous_heading = None
        self._last_pose = None

    def active_window(self, resolution: float) -> ActiveWindow:
        """The ``ActiveWindow`` tables for this parameter set and cell size (cached)."""
        p = self.config.planner
        if self._table is None or not self._table.matches(p.window_cells, p.n_sectors,
                                                          resolution, self.r_obs):
            self._table = ActiveWindow.build(p.window_cells, p.n_sectors, resolution,
                                             self.r_obs)
        return self._table

    def speed_estimate(self, pose: Pose) -> float:
        """Current speed (m/s): distance flown since the last decision / planner period,
        at most v_max; 0 at the first decision after a reset (episodes start hovering)."""
        if self._last_pose is None:
            return 0.0
        flown = math.hypot(pose.x - self._last_pose.x, pose.y - self._last_pose.y)
        return min(flown / self.config.sim.planner_period_s,
                   self.config.vehicle.max_speed_mps)

    def previous_sector(self, pose: Pose) -> float:
        """k_{d,n−1}: the last commanded direction as a sector (the yaw before any)."""
        heading = pose.yaw if self._previous_heading is None else self._previous_heading
        return float(np.mod(heading / sector_width(self.config.planner.n_sectors),
                            self.config.planner.n_sectors))

    def _plan(self, grid, table: ActiveWindow, pose: Pose, goal, speed: float) -> Plan:
        raise NotImplementedError

    def _speed(self, grid, table: ActiveWindow, pose: Pose, heading: float,
               goal) -> float:
        v = self.config.vehicle
        speed = cruise_speed(heading, pose.yaw, v.max_speed_mps)
        speed = min(speed, goal_reach_speed(pose.distance_to(goal),
                                            angle_diff(pose.bearing_to(goal), pose.yaw),
                                            v.max_yaw_rate))
        if self.config.planner.brake_limit:
            window = grid.window(pose.x, pose.y, table.size)
            # brake for every cell not yet declared free (c >= initial): the vehicle may
            # plan through unexplored space (§3.2) but must be able to stop before it
            limit = (grid.config.initial if self.config.planner.brake_unknown
                     else grid.threshold)
            dx, dy = obstacle_offsets(window, limit, table, pose, grid.geometry)
            reach = v.radius_m + grid.geometry.resolution / math.sqrt(2.0)
            ahead = free_distance(dx, dy, heading, reach)
            speed = min(speed, stopping_speed(ahead, v.max_accel_mps2,
                                              self.config.sim.planner_period_s))
        return speed

    def decide(self, grid, pose: Pose, goal) -> Decision:
        """Build the histograms, choose a direction and command it (or stop and turn)."""
        start = time.perf_counter()
        table = self.active_window(grid.geometry.resolution)
        speed = self.speed_estimate(pose)
        self._last_pose = pose
        plan = self._plan(grid, table, pose, goal, speed)
        n = self.config.planner.n_sectors
        trapped = False
        command = self._escape.command(pose.yaw, speed)
        escaping = command is not None
        if not escaping and plan.chosen is None:
            trapped = True
            self._escape.start(pose.yaw)
            command = self._escape.command(pose.yaw, speed)
        if command is None:
            heading = sector_angle(plan.chosen, n)
            command = Command(heading=heading,
                              speed=self._speed(grid, table, pose, heading, goal))
        self._previous_heading = command.heading
        details = {
            "candidates": plan.candidates,
            "chosen_sector": None if (escaping or trapped) else plan.chosen,
            "escaping": escaping,
            "speed_estimate": speed,
            "pose": pose,
            "goal": (float(goal[0]), float(goal[1])),
            "resolution": table.resolution,
            "r_obs": self.r_obs,
            "tree": [],
            **plan.details,
        }
        return Decision(command=command, trapped=trapped, searched=plan.searched,
                        compute_s=time.perf_counter() - start, details=details)


class VFHPlanner(HistogramPlanner):
    """VFH of §4.1: smoothed polar density, one threshold, least deviation from target.

    ``Decision.details``: ``density`` (h_k, 4.5), ``primary`` (h'_k, 4.6 — the
    histogram that is thresholded), ``binary`` and ``masked`` (both h'_k >
    vfh_threshold: VFH has neither hysteresis nor a turning mask), ``thresholds``,
    ``magnitudes`` (float32 ``(w_s, w_s)``, 4.4), ``candidates`` as (sector, Δ(c, k_t)),
    ``chosen_sector``, ``target_sector``.
    """

    name = "vfh"

    def _plan(self, grid, table: ActiveWindow, pose: Pose, goal, speed: float) -> Plan:
        p = self.config.planner
        window = grid.window(pose.x, pose.y, p.window_cells)
        m = cell_magnitudes(window, grid.threshold, table)                # eq. 4.4
        density = polar_density(m, table)                                 # eq. 4.5
        smooth = smoothed_density(density, p.smoothing_l)                 # eq. 4.6
        threshold = thresholds(self.config).vfh
        blocked = smooth > threshold
        kt = target_sector(pose, goal, p.n_sectors)
        candidates = candidate_directions(~blocked, kt, p.s_max)
        costs = [(c, sector_delta(c, kt, p.n_sectors)) for c in candidates]
        chosen = min(costs, key=lambda item: item[1])[0] if costs else None
        details = {"density": density, "primary": smooth, "binary": blocked,
                   "masked": blocked.copy(), "thresholds": (threshold,),
                   "magnitudes": m.astype(np.float32), "target_sector": kt}
        return Plan(chosen, costs, details)
