"""What the vehicle's limits imply for a planner's command, each written once.

* ``STOPPED_MPS``: below this forward speed the vehicle counts as stopped: it may yaw in
  place without flying an arc;
* ``heading_tolerance``: a yaw within half a sector α/2 of a heading points there;
* ``LOOK_STEP``: a look round yaws in place in steps of 120° (three make a full turn),
  so that the panning sonar sweeps every direction;
* ``stopping_speed``: the highest speed from which the vehicle stops within a distance,
  flying on for one planner period and then braking at a_max;
* ``goal_reach_speed``, ``approach_speed``: the highest speed at which the goal stays
  outside the turning circles of r_t = v / ω_max (as in eq. 4.14–4.17);
* ``brake_reach_m``, ``braking_speed``: the brake — how near the line of flight a mapped
  cell stops the vehicle, and the speed that stops it short of the first such cell;
* ``limited_speed``: the command's speed, ``nominal_speed`` under the two limits above
  as ``planner.goal_approach_limit`` and ``planner.brake_limit`` switch them on.

The vehicle's own derived quantities are the vehicle group's: the turn radius r_t
(``VehicleConfig.turn_radius_m``) and the time of a stop-and-yaw manoeuvre
(``VehicleConfig.stop_and_yaw_s``); r_obs of eq. 4.8 is ``Config.r_obs_m``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.geometry import Pose, angle_diff, sector_width
from sonarnav.planning.base import Observation, nominal_speed
from sonarnav.planning.clearance import window_free_distance
from sonarnav.planning.histogram import ActiveWindow

STOPPED_MPS = 0.05     # below this speed (m/s) the vehicle may yaw in place
LOOK_STEP = 2.0 * math.pi / 3.0   # one yaw step (rad) of a look round


def heading_tolerance(n_sectors: int) -> float:
    """Half a sector, α/2 (rad): a yaw this close to a heading counts as pointing there."""
    return 0.5 * sector_width(n_sectors)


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


def approach_speed(pose: Pose, goal, max_yaw_rate: float) -> float:
    """``goal_reach_speed`` for ``goal`` (m) seen from ``pose``: its distance and its
    bearing error off the nose; ``max_yaw_rate`` ω_max (rad/s)."""
    return goal_reach_speed(pose.distance_to(goal),
                            angle_diff(pose.bearing_to(goal), pose.yaw), max_yaw_rate)


def brake_reach_m(radius_m: float, resolution: float, buffer_m: float = math.inf) -> float:
    """How near (m) the line of flight the centre of a mapped cell stops the vehicle: the
    body radius plus half a cell diagonal (the cell may reach into the body's path), or
    plus ``buffer_m`` if that is less (the buffer the planner keeps anyway: a narrow door
    stays passable with a small one)."""
    return radius_m + min(resolution / math.sqrt(2.0), buffer_m)


def braking_speed(grid, table: ActiveWindow, pose: Pose, headings: Iterable[float],
                  reach: float, *, unknown_blocks: bool, max_accel: float,
                  period_s: float) -> float:
    """``stopping_speed`` (m/s) for the least free distance along ``headings`` (rad) over
    the active window (``clearance.window_free_distance`` with ``reach``, m): the vehicle
    stops short of the first blocking cell, flying on for ``period_s`` (s) first."""
    ahead = min(window_free_distance(grid, table, pose, heading, reach,
                                     unknown_blocks=unknown_blocks) for heading in headings)
    return stopping_speed(ahead, max_accel, period_s)


def limited_speed(config: Config, observation: Observation, table: ActiveWindow,
                  heading: float, reach: float, brake_headings: Iterable[float]) -> float:
    """The speed (m/s) of a command towards ``heading`` (rad): ``nominal_speed``, no faster
    than keeps the goal reachable (``planner.goal_approach_limit``, ``approach_speed``)
    nor than stops short of the cells within ``reach`` (m) of the lines along
    ``brake_headings`` (``planner.brake_limit``; with ``planner.brake_unknown`` cells not
    yet declared free count too: the vehicle may plan through unexplored space, §3.2,
    but must be able to stop before it)."""
    v, p, pose = config.vehicle, config.planner, observation.pose
    speed = nominal_speed(heading, pose.yaw, config)
    if p.goal_approach_limit:
        speed = min(speed, approach_speed(pose, observation.goal, v.max_yaw_rate))
    if p.brake_limit:
        speed = min(speed, braking_speed(observation.grid, table, pose, brake_headings,
                                         reach, unknown_blocks=p.brake_unknown,
                                         max_accel=v.max_accel_mps2,
                                         period_s=observation.period_s))
    return speed
