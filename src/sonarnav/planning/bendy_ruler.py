"""BendyRuler: probe bearings round the vehicle, fly the most open one towards the goal.

ArduPilot's horizontal object-avoidance path planner (Copter and Rover 4.x, ``OA_TYPE = 1``;
the wiki's "Object Avoidance with Bendy Ruler" and the parameter descriptions of
``OA_BR_LOOKAHEAD``, ``OA_MARGIN_MAX``, ``OA_BR_CONT_RATIO`` and ``OA_BR_CONT_ANGLE``), run
on the vehicle's own certainty grid: cells at or above the occupancy threshold are the
obstacles, as in the histograms; the planner never sees the truth world.

Algorithm at a glance
---------------------
1. Look-ahead: the probe length L_c lives in [L/2, L] (L = ``bendy.lookahead_m``,
   OA_BR_LOOKAHEAD); step 1 probes L_1 = min(L_c, distance to the goal).
2. Margin of a probe, a segment (``probe_margin``): the distance from the segment to the
   nearest occupied cell's centre minus the vehicle's radius (m) — by how much the body
   would clear what is mapped flying it. The vehicle's own cell does not count (as in
   ``clearance.obstacle_offsets``).
3. Step 1: bearings θ_goal + i·5°, |i·5°| ≤ 170°, in order of increasing deviation, left
   (counter-clockwise) before right, each probed out to L_1.
4. Step 2 (two-step): the first bearing whose margin exceeds OA_MARGIN_MAX (here
   ``planner.r_buffer_m``: margin > r_buffer ⟺ the centre stays farther than r_obs of
   eq. 4.8 from every cell, the clearance VFH+ keeps) from whose end one of three probes —
   towards the goal and 45° either side of it, out to min(L_c, the distance from there to
   the goal) — also clears it, is chosen, and L_c grows by 10 %. The goal bearing with a
   clear probe straight on to the goal is ``direct``: nothing to avoid.
5. Resisting bearing changes (OA_BR_CONT_RATIO, OA_BR_CONT_ANGLE: ``bendy.cont_ratio``,
   ``bendy.cont_angle_deg``): a two-step bearing more
   than the angle away from the previous one replaces it only if its margin is at least
   the ratio times the margin along the previous bearing (probed again from here); a
   ``direct`` decision forgets the previous bearing. Addition: the previous bearing is
   kept only while it still clears OA_MARGIN_MAX.
6. Fallbacks: no two-step bearing — of those clearing the margin in step 1 the one
   nearest the vehicle's heading (``one-step``; L_c grows 5 %); none clears it — the one
   with the largest margin (``best-margin``; L_c shrinks 10 %), flown as far as the brake
   allows. Addition: when no probe has a positive margin, step 1 is probed again at the
   shortest look-ahead L/2; if still none has, every probe would touch a mapped cell
   within L/2: ``trapped``, the vehicle stops and then yaws in place towards the
   best-margin bearing (its sonars look there).
7. Command: the chosen bearing at ``nominal_speed``, slowed near the goal as the VFH family
   does (``goal_reach_speed``, yaw-rate limit) and limited so the vehicle can stop within
   the free distance (``stopping_speed``) along both the commanded heading and its
   present heading — it flies along its nose while it turns.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config, check_ranges, param, register_group
from sonarnav.geometry import Pose, angle_diff, wrap_angle
from sonarnav.jit import angle_diff as wrapped
from sonarnav.jit import kernel
from sonarnav.planning.base import Decision, Observation
from sonarnav.planning.histogram import ActiveWindow
from sonarnav.planning.motion import STOPPED_MPS, brake_reach_m, limited_speed
from sonarnav.planning.registry import register
from sonarnav.types import Command

BEARING_STEP = math.radians(5.0)       # ArduPilot probes every 5° round the vehicle ...
MAX_DEVIATION = math.radians(170.0)    # ... out to 170° either side of the goal bearing
STEP2_OFFSETS = np.radians([0.0, 45.0, -45.0])  # step 2: at the goal and 45° either side
GROW_TWO_STEP, GROW_ONE_STEP, SHRINK = 1.1, 1.05, 0.9  # L_c after each outcome (ArduPilot)
MIN_LOOKAHEAD = 0.5                    # L_c >= this fraction of OA_BR_LOOKAHEAD


@register_group("bendy")
@dataclass(frozen=True)
class BendyRulerConfig:
    """BendyRuler (ArduPilot's object avoidance, ``planning.bendy_ruler``); its
    OA_MARGIN_MAX is ``planner.r_buffer_m``, the clearance VFH+ keeps (eq. 4.8)."""

    lookahead_m: float = param(2.4, "m", "OA_BR_LOOKAHEAD: longest probe (the active "
                               "window's radius)", 0, 50, open_lo=True)
    cont_ratio: float = param(1.5, "", "OA_BR_CONT_RATIO (ArduPilot's default); 0 = off",
                              0, 100)
    cont_angle_deg: float = param(75.0, "deg", "OA_BR_CONT_ANGLE (ArduPilot's default)",
                                  0, 180)

    def __post_init__(self) -> None:
        check_ranges(self)


def _probe_offsets() -> np.ndarray:
    n = round(MAX_DEVIATION / BEARING_STEP)
    steps = np.arange(1, n + 1) * BEARING_STEP
    return np.concatenate(([0.0], np.column_stack((steps, -steps)).ravel()))


PROBE_OFFSETS = _probe_offsets()       # 0, +5°, −5°, … +170°, −170° (rad)


def probe_bearings(goal_bearing: float) -> np.ndarray:
    """Step 1's bearings (rad, map frame, wrapped), shape (69,): the goal bearing, then
    ±5°, ±10°, … ±170° off it, left (counter-clockwise) before right."""
    return np.asarray(wrap_angle(goal_bearing + PROBE_OFFSETS))


@kernel
def occupied_points(counts, grid, threshold: int, x: float, y: float, reach: float):
    """Centres ``(px, py)`` (m, map frame) of the occupied cells (count >= ``threshold``)
    within the square of half-side ``reach`` (m) round ``(x, y)``, the cell containing
    ``(x, y)`` excepted; ``grid`` = (origin_x, origin_y, resolution, width, height) as
    ``CertaintyGrid._grid_params``. Cells beyond the grid are free, as
    ``CertaintyGrid.window`` reads them."""
    ox, oy, res = grid[0], grid[1], grid[2]
    width, height = int(grid[3]), int(grid[4])
    ix = math.floor((x - ox) / res)
    iy = math.floor((y - oy) / res)
    n = math.ceil(reach / res)
    x0, x1 = max(ix - n, 0), min(ix + n + 1, width)
    y0, y1 = max(iy - n, 0), min(iy + n + 1, height)
    size = max(x1 - x0, 0) * max(y1 - y0, 0)
    px, py = np.empty(size), np.empty(size)
    count = 0
    for gy in range(y0, y1):
        for gx in range(x0, x1):
            if counts[gy, gx] >= threshold and not (gx == ix and gy == iy):
                px[count] = ox + (gx + 0.5) * res
                py[count] = oy + (gy + 0.5) * res
                count += 1
    return px[:count], py[:count]


@kernel
def probe_margin(x: float, y: float, bearing: float, length: float, px, py,
                 body_radius: float) -> float:
    """Margin (m) of one probe from ``(x, y)`` along ``bearing`` (rad) out to ``length``
    (m): the distance from the segment to the nearest of the points ``(px, py)`` (m)
    minus ``body_radius`` (m); ``inf`` without points. A probe of length 0 is its start."""
    ux, uy = length * detmath.cos(bearing), length * detmath.sin(bearing)
    length2 = ux * ux + uy * uy
    best = math.inf
    for m in range(px.size):
        dx, dy = px[m] - x, py[m] - y
        t = 0.0
        if length2 > 0.0:
            t = min(max((dx * ux + dy * uy) / length2, 0.0), 1.0)
        ex, ey = dx - t * ux, dy - t * uy
        best = min(best, ex * ex + ey * ey)
    return math.sqrt(best) - body_radius


@kernel
def step1_margins(x: float, y: float, bearings, length: float, px, py,
                  body_radius: float):
    """Step 1: ``probe_margin`` of every bearing of ``bearings`` (rad) from ``(x, y)``."""
    margins = np.empty(bearings.size)
    for k in range(bearings.size):
        margins[k] = probe_margin(x, y, bearings[k], length, px, py, body_radius)
    return margins


@kernel
def step2_margins(x: float, y: float, goal_x: float, goal_y: float, bearings, margins,
                  step1: float, lookahead: float, margin_max: float, offsets, px, py,
                  body_radius: float):
    """Step 2 from the end of every step-1 probe whose margin exceeds ``margin_max``:
    probes along the bearing to the goal plus each of ``offsets`` (rad), out to
    min(``lookahead``, the distance to the goal) (m). Returns ``(from, bearings,
    margins, lengths)``: indices into ``bearings`` (n,), the step-2 bearings (n, k,
    wrapped) and margins (n, k) and the probe lengths (n,)."""
    rows = np.flatnonzero(margins > margin_max)
    out_bearings = np.empty((rows.size, offsets.size))
    out_margins = np.empty((rows.size, offsets.size))
    lengths = np.empty(rows.size)
    for r in range(rows.size):
        b = bearings[rows[r]]
        ex, ey = x + step1 * detmath.cos(b), y + step1 * detmath.sin(b)
        lengths[r] = min(lookahead, detmath.hypot(goal_x - ex, goal_y - ey))
        to_goal = detmath.atan2(goal_y - ey, goal_x - ex)
        for m in range(offsets.size):
            b2 = wrapped(to_goal + offsets[m], 0.0)                  # in (−π, π]
            out_bearings[r, m] = b2
            out_margins[r, m] = probe_margin(ex, ey, b2, lengths[r], px, py, body_radius)
    return rows, out_bearings, out_margins, lengths


@dataclass(frozen=True, eq=False)
class BendyRulerRecord:
    """``Decision.record`` of BendyRuler: one decision's probes and choice.

    ``pose`` and ``goal`` of the decision; ``lookahead_m`` L_1, the step-1 probe length
    (m); ``margin_max_m`` OA_MARGIN_MAX (m); ``bearings`` (69,) the step-1 bearings (rad,
    map frame, in probe order) and ``margins`` (69,) theirs (m); step 2 of every bearing
    that cleared the margin: ``step2_from`` (n,) indices into ``bearings``,
    ``step2_bearings`` and ``step2_margins`` (n, 3) (rad, m), ``step2_lengths`` (n,)
    (m); ``mode`` one of
    ``direct``, ``two-step``, ``one-step``, ``best-margin``, ``trapped``; ``chosen`` the
    bearing flown (rad; None when trapped); ``resisted`` True when the previous bearing
    was kept (step 5) and ``previous_margin`` its margin (m, None when not probed);
    ``speed`` the commanded speed (m/s).
    """

    pose: Pose
    goal: tuple[float, float]
    lookahead_m: float
    margin_max_m: float
    bearings: np.ndarray
    margins: np.ndarray
    step2_from: np.ndarray
    step2_bearings: np.ndarray
    step2_margins: np.ndarray
    step2_lengths: np.ndarray
    mode: str
    chosen: float | None
    resisted: bool
    previous_margin: float | None
    speed: float


@dataclass(frozen=True)
class _Choice:
    mode: str
    bearing: float
    resisted: bool = False
    previous_margin: float | None = None


@register("bendy-ruler", aliases=("bendyruler",))
class BendyRulerPlanner:
    """ArduPilot-style BendyRuler: 5° probes round the vehicle, two-step look-ahead, resists
    bearing changes (OA_BR_CONT_RATIO / OA_BR_CONT_ANGLE), on the certainty grid.

    State between decisions: the look-ahead L_c and the previous two-step bearing;
    ``reset`` clears both. Draws no random numbers.
    """

    name = "bendy-ruler"

    def __init__(self, config: Config) -> None:
        self.config = config
        bendy = config.group(BendyRulerConfig)
        self.margin_max = config.planner.r_buffer_m
        self.lookahead = bendy.lookahead_m
        self.cont_ratio = bendy.cont_ratio
        self.cont_angle = math.radians(bendy.cont_angle_deg)
        self._current = self.lookahead
        self._previous: float | None = None

    def reset(self, rng: np.random.Generator | None = None) -> None:
        """Back to the full look-ahead, no previous bearing (``rng`` is unused)."""
        self._current = self.lookahead
        self._previous = None

    def decide(self, observation: Observation) -> Decision:
        pose, goal = observation.pose, observation.goal
        radius = self.config.vehicle.radius_m
        self._current = min(max(self._current, MIN_LOOKAHEAD * self.lookahead),
                            self.lookahead)
        step1 = min(self._current, pose.distance_to(goal))
        grid = observation.grid
        px, py = occupied_points(grid.counts, grid._grid_params, grid.threshold, pose.x,
                                 pose.y, 2 * self._current + radius + self.margin_max)
        bearings = probe_bearings(pose.bearing_to(goal))
        margins = step1_margins(pose.x, pose.y, bearings, step1, px, py, radius)
        shortest = min(MIN_LOOKAHEAD * self.lookahead, step1)
        if np.max(margins) <= 0 and shortest < step1:    # step 6: is it boxed in?
            step1 = shortest
            margins = step1_margins(pose.x, pose.y, bearings, step1, px, py, radius)
        step2_from, step2_bearings, margins2, step2_lengths = step2_margins(
            pose.x, pose.y, float(goal[0]), float(goal[1]), bearings, margins, step1,
            self._current, self.margin_max, STEP2_OFFSETS, px, py, radius)
        choice = self._choose(pose, bearings, margins, step2_from, margins2, step1,
                              (px, py))
        trapped = choice.mode == "trapped"
        if trapped:
            moving = observation.state.speed > STOPPED_MPS
            command = Command(pose.yaw if moving else choice.bearing, 0.0)
        else:
            command = Command(choice.bearing, self._speed(observation, choice.bearing))
        record = BendyRulerRecord(
            pose=pose, goal=(float(goal[0]), float(goal[1])), lookahead_m=step1,
            margin_max_m=self.margin_max, bearings=bearings, margins=margins,
            step2_from=step2_from, step2_bearings=step2_bearings,
            step2_margins=margins2, step2_lengths=step2_lengths, mode=choice.mode,
            chosen=None if trapped else choice.bearing, resisted=choice.resisted,
            previous_margin=choice.previous_margin, speed=command.speed)
        return Decision(command=command, direction=None if trapped else choice.bearing,
                        trapped=trapped, record=record)

    def _choose(self, pose: Pose, bearings, margins, step2_from, step2_margins,
                step1: float, points) -> _Choice:
        """Steps 4–6: the bearing to fly, and how it was found; updates L_c."""
        two_step = np.flatnonzero((step2_margins > self.margin_max).any(axis=1))
        if two_step.size:
            self._current = min(self.lookahead, self._current * GROW_TWO_STEP)
            row = int(two_step[0])
            index = int(step2_from[row])
            if index == 0 and step2_margins[row, 0] > self.margin_max:
                self._previous = None
                return _Choice("direct", float(bearings[0]))
            return self._resist_change(pose, float(bearings[index]), step1, points)
        if step2_from.size:
            self._current = min(self.lookahead, self._current * GROW_ONE_STEP)
            passing = bearings[step2_from]
            nearest = int(np.argmin(np.abs(angle_diff(passing, pose.yaw))))
            return _Choice("one-step", float(passing[nearest]))
        self._current = max(MIN_LOOKAHEAD * self.lookahead, self._current * SHRINK)
        best = int(np.argmax(margins))
        mode = "best-margin" if margins[best] > 0 else "trapped"
        return _Choice(mode, float(bearings[best]))

    def _resist_change(self, pose: Pose, bearing: float, step1: float, points) -> _Choice:
        """Step 5: keep the previous bearing unless ``bearing`` is clearly better."""
        previous, (px, py) = self._previous, points
        if (previous is None or self.cont_ratio <= 0
                or abs(angle_diff(bearing, previous)) <= self.cont_angle):
            self._previous = bearing
            return _Choice("two-step", bearing)
        radius = self.config.vehicle.radius_m
        new_margin, old_margin = (probe_margin(pose.x, pose.y, b, step1, px, py, radius)
                                  for b in (bearing, previous))
        if old_margin > self.margin_max and new_margin < self.cont_ratio * old_margin:
            return _Choice("two-step", previous, True, float(old_margin))
        self._previous = bearing
        return _Choice("two-step", bearing, False, float(old_margin))

    def _speed(self, observation: Observation, heading: float) -> float:
        """Step 7: ``motion.limited_speed``, braking along both the commanded heading and
        the present one (``planner.goal_approach_limit``, ``brake_limit``,
        ``brake_unknown`` as for the VFH family)."""
        p, pose, grid = self.config.planner, observation.pose, observation.grid
        table = ActiveWindow.cached(p.window_cells, p.n_sectors, grid.geometry.resolution,
                                    self.config.r_obs_m)
        reach = brake_reach_m(self.config.vehicle.radius_m, grid.geometry.resolution)
        return limited_speed(self.config, observation, table, heading, reach,
                             (heading, pose.yaw))
