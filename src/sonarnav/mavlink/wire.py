"""What crosses the wire, both ways: the project's values as MAVLink 2 messages and back.

Both ends use these functions (the simulated vehicle, ``vehicle``, and the companion,
``companion``), so each value is encoded in one place and decoded in one place; the
frames are ``frames``'. What the vehicle sends is sensor data only:

* ``DISTANCE_SENSOR`` per sonar reading (``MAV_DISTANCE_SENSOR_ULTRASOUND``): ``id`` 0
  the forward sonar (``MAV_SENSOR_ROTATION_NONE``), 1 the panning sonar
  (``MAV_SENSOR_ROTATION_CUSTOM``, its pan angle in ``quaternion``), 2 the downward sonar
  (``MAV_SENSOR_ROTATION_PITCH_270``). Ranges in whole centimetres (MAVLink's unit); no
  echo within range is ``max_distance + 1`` (out of range, as PX4 and ArduPilot read
  it). The EZ4 reports whole inches, so the companion snaps the centimetres back to the
  sensor's quantum (``sonar.quantum_m``, when it is at least 2 cm): the range the sonar
  reported, to the bit.
* the odometry of each physics tick: with a positioning system
  (``localization.method = truth``), ``ATTITUDE`` then ``LOCAL_POSITION_NED`` of the
  pose it measured; otherwise ``ODOMETRY`` with the body-frame velocity (optic flow,
  ``MAV_FRAME_BODY_FRD``) and the gyro's yaw rate, no pose. At take-off, once, the
  known start pose as ``ATTITUDE`` + ``LOCAL_POSITION_NED`` at time 0.

The companion sends ``SET_POSITION_TARGET_LOCAL_NED`` in ``MAV_FRAME_LOCAL_NED``:
velocity along the nose (the believed yaw) at the commanded speed, and the commanded
heading as the yaw target (position, acceleration and yaw rate ignored). The vehicle
reads speed = |(vx, vy)| and heading = yaw; a setpoint that ignores yaw but gives a yaw
rate turns at that rate instead.

Times: ``time_boot_ms`` / ``time_usec`` are the vehicle's simulated time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from sonarnav import detmath
from sonarnav.config import SonarConfig
from sonarnav.mavlink import frames
from sonarnav.types import Command, Measurement, OdometrySample, VehicleState

SONAR_IDS = {"forward": 0, "pan": 1, "down": 2}
SONAR_NAMES = {v: k for k, v in SONAR_IDS.items()}

MAV_DISTANCE_SENSOR_ULTRASOUND = 1
MAV_FRAME_LOCAL_NED = 1
MAV_FRAME_BODY_FRD = 12
MAV_FRAME_LOCAL_FRD = 20
MAV_ESTIMATOR_TYPE_VIO = 3
# POSITION_TARGET_TYPEMASK
IGNORE_POSITION = 1 | 2 | 4
IGNORE_VELOCITY = 8 | 16 | 32
IGNORE_ACCELERATION = 64 | 128 | 256
IGNORE_YAW = 1024
IGNORE_YAW_RATE = 2048
VELOCITY_AND_YAW = IGNORE_POSITION | IGNORE_ACCELERATION | IGNORE_YAW_RATE
UINT16_MAX = 65535


def ms(t_s: float) -> int:
    """A time (s) as ``time_boot_ms``."""
    return round(t_s * 1000.0)


def ns(t_s: float) -> int:
    """A time (s) as a TIMESYNC stamp (ns)."""
    return round(t_s * 1e9)


def centimetres(range_m: float) -> int:
    """A range (m) in whole centimetres, clipped to MAVLink's uint16."""
    return min(max(round(range_m * 100.0), 0), UINT16_MAX - 1)


def distance_sensor(mav, t_s: float, sonar: str, bearing: float, range_m: float,
                    config: SonarConfig):
    """The ``DISTANCE_SENSOR`` message of one reading of ``sonar`` ("forward", "pan" or
    "down") at ``bearing`` (rad, FLU; ignored for the down sonar)."""
    lo, hi = centimetres(config.min_range_m), centimetres(config.max_range_m)
    current = centimetres(range_m) if math.isfinite(range_m) else hi + 1
    if sonar == "down":
        orientation, q = frames.ROTATION_PITCH_270, (0.0, 0.0, 0.0, 0.0)
    elif sonar == "forward" and bearing == 0.0:
        orientation, q = frames.ROTATION_NONE, (0.0, 0.0, 0.0, 0.0)
    else:
        orientation, q = frames.ROTATION_CUSTOM, frames.bearing_to_quaternion(bearing)
    fov = math.radians(2.0 * config.half_angle_deg)
    return mav.distance_sensor_encode(ms(t_s), lo, hi, current,
                                      MAV_DISTANCE_SENSOR_ULTRASOUND, SONAR_IDS[sonar],
                                      orientation, 255, fov, fov, q)


def reading_range(msg, config: SonarConfig) -> float:
    """The range (m) of a ``DISTANCE_SENSOR`` message: nan outside [min, max] (no echo),
    snapped to ``config.quantum_m`` when that is at least 2 cm and clamped to the
    sonar's limits as the sonar itself does."""
    current = int(msg.current_distance)
    if not msg.min_distance <= current <= msg.max_distance:
        return math.nan
    r = current / 100.0
    if config.quantum_m >= 0.02:
        r = round(r / config.quantum_m) * config.quantum_m
    return min(max(r, config.min_range_m), config.max_range_m)


def reading_bearing(msg) -> float:
    """The bearing (rad, FLU) of a horizontal ``DISTANCE_SENSOR``; nan if not one."""
    return frames.orientation_bearing(int(msg.orientation), tuple(msg.quaternion))


def measurement(msg, config: SonarConfig) -> Measurement | None:
    """A forward or panning sonar's ``DISTANCE_SENSOR`` as a ``Measurement`` (None for
    another sensor or an orientation that is not horizontal)."""
    name = SONAR_NAMES.get(int(msg.id))
    bearing = reading_bearing(msg)
    if name not in ("forward", "pan") or not math.isfinite(bearing):
        return None
    return Measurement(msg.time_boot_ms / 1000.0, name, bearing, reading_range(msg, config))


def pose_messages(mav, t_s: float, state: VehicleState) -> list:
    """``ATTITUDE`` then ``LOCAL_POSITION_NED`` of ``state`` at ``t_s`` (s)."""
    yaw = frames.yaw_enu_to_ned(state.yaw)
    vn, ve = frames.velocity_along(state.yaw, state.speed)
    north, east, down = frames.enu_to_ned(state.x, state.y, state.altitude)
    t = ms(t_s)
    return [mav.attitude_encode(t, 0.0, 0.0, yaw, 0.0, 0.0,
                                frames.rate_flu_to_frd(state.yaw_rate)),
            mav.local_position_ned_encode(t, north, east, down, vn, ve, 0.0)]


def state_of(attitude, position) -> VehicleState:
    """The ``VehicleState`` of an ``ATTITUDE`` and a ``LOCAL_POSITION_NED`` message."""
    x, y, up = frames.ned_to_enu(position.x, position.y, position.z)
    yaw_ned = float(attitude.yaw)
    return VehicleState(float(x), float(y), frames.yaw_ned_to_enu(yaw_ned),
                        frames.forward_speed(position.vx, position.vy, yaw_ned), float(up),
                        frames.rate_frd_to_flu(float(attitude.yawspeed)))


def odometry_message(mav, sample: OdometrySample):
    """``ODOMETRY`` of a motion-sensor sample: body-frame (FRD) velocity and yaw rate,
    no pose (NaN position and quaternion, unknown covariances)."""
    forward, right, down = frames.flu_to_frd(sample.forward_mps, sample.left_mps, 0.0)
    nan = math.nan
    return mav.odometry_encode(round(sample.t_s * 1e6), MAV_FRAME_LOCAL_FRD,
                               MAV_FRAME_BODY_FRD, nan, nan, nan, (nan, nan, nan, nan),
                               forward, right, down, 0.0, 0.0,
                               frames.rate_flu_to_frd(sample.yaw_rate),
                               [nan] * 21, [nan] * 21, 0, MAV_ESTIMATOR_TYPE_VIO, 0)


def odometry_sample(msg, previous_us: int) -> OdometrySample:
    """The motion-sensor sample of an ``ODOMETRY`` message whose previous one was
    stamped ``previous_us`` (µs)."""
    forward, left, _ = frames.frd_to_flu(float(msg.vx), float(msg.vy), float(msg.vz))
    return OdometrySample(msg.time_usec / 1e6, (msg.time_usec - previous_us) / 1e6,
                          forward, left, frames.rate_frd_to_flu(float(msg.yawspeed)))


def setpoint(mav, t_s: float, target: tuple[int, int], command: Command, yaw: float):
    """The ``SET_POSITION_TARGET_LOCAL_NED`` of ``command`` for a vehicle whose nose
    points at ``yaw`` (rad, ENU): velocity along the nose, the heading as yaw target."""
    vn, ve = frames.velocity_along(yaw, command.speed)
    return mav.set_position_target_local_ned_encode(
        ms(t_s), target[0], target[1], MAV_FRAME_LOCAL_NED, VELOCITY_AND_YAW,
        0.0, 0.0, 0.0, vn, ve, 0.0, 0.0, 0.0, 0.0,
        frames.yaw_enu_to_ned(command.heading), 0.0)


@dataclass(frozen=True)
class Setpoint:
    """A setpoint as the vehicle keeps it: ``speed`` (m/s) and either a ``heading``
    (rad, ENU) or, when it gave none, a ``yaw_rate`` (rad/s, FLU)."""

    speed: float
    heading: float | None
    yaw_rate: float

    def command(self, yaw: float, dt_s: float) -> Command:
        """The command for the next ``dt_s`` (s) of a vehicle at ``yaw`` (rad)."""
        if self.heading is not None:
            return Command(self.heading, self.speed)
        return Command(yaw + self.yaw_rate * dt_s, self.speed)


def read_setpoint(msg) -> Setpoint | None:
    """The ``Setpoint`` of a ``SET_POSITION_TARGET_LOCAL_NED``, or None if the vehicle
    cannot fly it (another frame, a position or acceleration target, non-finite
    values)."""
    mask = int(msg.type_mask)
    if (int(msg.coordinate_frame) != MAV_FRAME_LOCAL_NED
            or mask & IGNORE_POSITION != IGNORE_POSITION
            or mask & IGNORE_ACCELERATION != IGNORE_ACCELERATION):
        return None
    values: Sequence[float] = (msg.vx, msg.vy, msg.yaw, msg.yaw_rate)
    if not all(math.isfinite(v) for v in values):
        return None
    speed = 0.0 if mask & IGNORE_VELOCITY else detmath.hypot(msg.vx, msg.vy)
    heading = None if mask & IGNORE_YAW else frames.yaw_ned_to_enu(float(msg.yaw))
    rate = 0.0 if mask & IGNORE_YAW_RATE else frames.rate_frd_to_flu(float(msg.yaw_rate))
    return Setpoint(float(speed), heading, rate)
