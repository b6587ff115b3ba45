"""The values that pass between the stages of a tick: ``Measurement`` (a sensor → on
board), ``Reading`` (a measurement placed on a pose: on board → mapping),
``OdometrySample`` (the motion sensors → localisation), ``VehicleState`` (localisation →
planning) and ``Command`` (planning → vehicle).

A ``Measurement`` is what a sonar reports, in the body frame, with no pose: the vehicle
places it on the pose it believes it had at the measurement's time (``placed``). Only the
simulator knows the true pose.

They import nothing of sonarnav but ``geometry``, so every layer can use them.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from sonarnav import detmath
from sonarnav.geometry import Pose, wrap_angle


@dataclass(frozen=True)
class Reading:
    """One sonar measurement placed in the ``map`` frame.

    ``t_s`` time (s); ``sonar`` "forward" or "pan"; ``x``, ``y`` sensor position (m) and
    ``heading`` beam axis (rad), ``map`` frame, as placed on the pose the vehicle
    believed it had; ``range_m`` the reported range (m, ``math.nan`` = no return).
    """

    t_s: float
    sonar: str
    x: float
    y: float
    heading: float
    range_m: float


@dataclass(frozen=True)
class Measurement:
    """One sonar measurement in the body frame, as the sensor reports it.

    ``t_s`` time (s); ``sonar`` "forward" or "pan"; ``bearing`` the beam axis relative to
    the body x axis (rad, + left: 0 for the forward sonar, the pan feedback angle for the
    panning one); ``range_m`` the reported range (m, ``math.nan`` = no return). The
    sonars sit at the vehicle's centre (thesis §2.2).
    """

    t_s: float
    sonar: str
    bearing: float
    range_m: float

    def placed(self, pose: Pose) -> Reading:
        """This measurement as a ``Reading`` from ``pose`` (m, rad; ``map`` frame): the
        beam at the pose's position, along yaw + bearing wrapped to (−π, π] (the fixed
        forward sonar's along the yaw itself, unwrapped: the same bits)."""
        fixed = self.sonar == "forward" and self.bearing == 0.0
        heading = pose.yaw if fixed else wrap_angle(pose.yaw + self.bearing)
        return Reading(self.t_s, self.sonar, pose.x, pose.y, heading, self.range_m)


@dataclass(frozen=True)
class VehicleState:
    """Planar pose (m, rad), forward speed (m/s), altitude (m) and yaw rate (rad/s)."""

    x: float
    y: float
    yaw: float
    speed: float = 0.0
    altitude: float = 0.0
    yaw_rate: float = 0.0

    @functools.cached_property
    def pose(self) -> Pose:
        """The planar pose (built once: the state is immutable, and a decision asks for
        it several times)."""
        return Pose(self.x, self.y, self.yaw)


@dataclass(frozen=True)
class Belief:
    """What the on-board stack believes at an instant: its estimated ``state`` (the
    ``map`` → ``base_link`` pose of REP 105) and ``odom``, the pose in the ``odom`` frame
    (the motion sensors integrated alone: continuous, drifting; ``odom`` → ``base_link``).
    The correction a localisation makes is the ``map`` → ``odom`` transform between them
    (``map_to_odom``)."""

    state: VehicleState
    odom: Pose

    def map_to_odom(self) -> Pose:
        """The ``map`` → ``odom`` transform (x, y in m, yaw in rad): T_map_odom =
        T_map_base · T_odom_base⁻¹."""
        yaw = wrap_angle(self.state.yaw - self.odom.yaw)
        c, s = detmath.cos(yaw), detmath.sin(yaw)
        return Pose(self.state.x - (c * self.odom.x - s * self.odom.y),
                    self.state.y - (s * self.odom.x + c * self.odom.y), yaw)


@dataclass(frozen=True)
class OdometrySample:
    """What the motion sensors measured over the last ``dt_s`` (s), ending at ``t_s`` (s).

    ``forward_mps`` and ``left_mps`` the body-frame velocity (m/s, optic flow scaled by
    the height), ``yaw_rate`` (rad/s, gyro). ``fix`` is an absolute measurement of the
    whole state, given only by a perfect external positioning system
    (``localization.method = truth``, the thesis's known pose); otherwise None.
    """

    t_s: float
    dt_s: float
    forward_mps: float
    left_mps: float
    yaw_rate: float
    fix: VehicleState | None = None


@dataclass(frozen=True)
class Command:
    """What the vehicle should do until the next decision.

    heading : desired yaw in the ``map`` frame (rad); the vehicle yaws towards it at no
        more than its maximum yaw rate.
    speed : desired forward speed (m/s), 0 to hover; the vehicle reaches it with its
        acceleration limit.
    """

    heading: float
    speed: float
