"""The one place where MAVLink's frames meet the project's: NED/FRD ↔ REP 103 ENU/FLU.

MAVLink (and PX4, ArduPilot) use a local **NED** frame (x north, y east, z down; yaw
clockwise from north, seen from above) and a **FRD** body frame (x forward, y right,
z down). sonarnav uses REP 103: a local **ENU** frame (x east, y north, z up; yaw
counter-clockwise from east) and a **FLU** body frame (x forward, y left, z up). So:

* a position or velocity: (x, y, z)_NED = (y, x, −z)_ENU, and back the same way;
* a yaw: ψ_NED = π/2 − ψ_ENU (wrapped to (−π, π]), and back the same way;
* a yaw rate, a body velocity's lateral and vertical parts: the sign flips
  (r_FRD = −r_FLU; right = −left; down = −up);
* a sonar's bearing b (FLU, + left of the nose) as DISTANCE_SENSOR's ``quaternion``
  (``MAV_SENSOR_ROTATION_CUSTOM``: the sensor's rotation in the FRD body frame, w x y z):
  a turn by −b about the body z axis, q = (cos(−b/2), 0, 0, sin(−b/2)).

Every function is its own closed form (no matrices), written with ``sonarnav.detmath``
so that it gives the same bits on any CPU; ``tests/test_mavlink_frames.py`` checks the
round trips and quarter turns.
"""

from __future__ import annotations

import math

from sonarnav import detmath
from sonarnav.geometry import wrap_angle

HALF_PI = 0.5 * math.pi

# MAV_SENSOR_ORIENTATION values this module knows (common.xml)
ROTATION_NONE = 0           # forward
ROTATION_YAW_45 = 1         # ... ROTATION_YAW_315 = 7: FRD yaw n · 45°, positive right
ROTATION_PITCH_270 = 25     # downward
ROTATION_CUSTOM = 100       # the orientation is the message's quaternion


def enu_to_ned(x: float, y: float, z: float) -> tuple[float, float, float]:
    """A position or velocity (m, m/s) from ENU to NED: (north, east, down)."""
    return y, x, -z


def ned_to_enu(north: float, east: float, down: float) -> tuple[float, float, float]:
    """A position or velocity (m, m/s) from NED to ENU: (east, north, up)."""
    return east, north, -down


def yaw_enu_to_ned(yaw: float) -> float:
    """A heading (rad) counter-clockwise from east → clockwise from north, in (−π, π]."""
    return wrap_angle(HALF_PI - yaw)


def yaw_ned_to_enu(yaw: float) -> float:
    """A heading (rad) clockwise from north → counter-clockwise from east, in (−π, π]."""
    return wrap_angle(HALF_PI - yaw)


def rate_flu_to_frd(rate: float) -> float:
    """A yaw rate (rad/s) about FLU's z (up, + counter-clockwise) → about FRD's z (down)."""
    return -rate


def rate_frd_to_flu(rate: float) -> float:
    """A yaw rate (rad/s) about FRD's z (down, + clockwise) → about FLU's z (up)."""
    return -rate


def flu_to_frd(forward: float, left: float, up: float) -> tuple[float, float, float]:
    """A body-frame vector (m/s) from FLU to FRD: (forward, right, down)."""
    return forward, -left, -up


def frd_to_flu(forward: float, right: float, down: float) -> tuple[float, float, float]:
    """A body-frame vector (m/s) from FRD to FLU: (forward, left, up)."""
    return forward, -right, -down


def velocity_along(yaw_enu: float, speed: float) -> tuple[float, float]:
    """The NED (north, east) velocity (m/s) of flying at ``speed`` (m/s) along the ENU
    heading ``yaw_enu`` (rad)."""
    return speed * detmath.sin(yaw_enu), speed * detmath.cos(yaw_enu)


def forward_speed(v_north: float, v_east: float, yaw_ned: float) -> float:
    """The part (m/s) of the NED velocity along the nose at NED heading ``yaw_ned``."""
    return v_north * detmath.cos(yaw_ned) + v_east * detmath.sin(yaw_ned)


def bearing_to_quaternion(bearing: float) -> tuple[float, float, float, float]:
    """A sensor's bearing (rad, FLU: + left of the nose) as the (w, x, y, z) quaternion
    of its rotation in the FRD body frame (DISTANCE_SENSOR ``quaternion``)."""
    half = -0.5 * bearing
    return detmath.cos(half), 0.0, 0.0, detmath.sin(half)


def quaternion_to_bearing(q) -> float:
    """The FLU bearing (rad, + left, in (−π, π]) of a sensor whose FRD body-frame
    rotation is the quaternion ``q`` = (w, x, y, z): the yaw of its x axis (roll and
    pitch of the sensor ignored); nan for the zero quaternion (MAVLink: invalid)."""
    w, x, y, z = (float(c) for c in q)
    if w == x == y == z == 0.0:
        return math.nan
    # the sensor's x axis in the body frame: first column of the rotation matrix
    ax = w * w + x * x - y * y - z * z
    ay = 2.0 * (x * y + w * z)
    return wrap_angle(-detmath.atan2(ay, ax))


def orientation_bearing(orientation: int, quaternion=(0.0, 0.0, 0.0, 0.0)) -> float:
    """The FLU bearing (rad) of a horizontal sensor with DISTANCE_SENSOR ``orientation``
    (``MAV_SENSOR_ORIENTATION``): NONE 0; ROTATION_YAW_n·45 turns right by n·45° (FRD,
    as ArduPilot's ``RNGFND_ORIENT`` reads it); CUSTOM from the ``quaternion``; nan for
    any other (not a horizontal sensor)."""
    if orientation == ROTATION_NONE:
        return 0.0
    if ROTATION_YAW_45 <= orientation <= ROTATION_YAW_45 + 6:
        return wrap_angle(-orientation * (0.25 * math.pi))
    if orientation == ROTATION_CUSTOM:
        return quaternion_to_bearing(quaternion)
    return math.nan
