"""The values that pass between the stages of a tick: ``Reading`` (sensing → mapping),
``VehicleState`` (vehicle → planning) and ``Command`` (planning → vehicle).

They import nothing of sonarnav but ``geometry``, so every layer can use them.
"""

from __future__ import annotations

from dataclasses import dataclass

from sonarnav.geometry import Pose


@dataclass(frozen=True)
class Reading:
    """One sonar measurement.

    ``t_s`` time (s); ``sonar`` "forward" or "pan"; ``x``, ``y`` sensor position (m) and
    ``heading`` beam axis (rad), ``map`` frame; ``range_m`` the reported range (m,
    ``math.nan`` = no return); ``true_range_m`` the noise-free nearest echo (m, ``inf``
    when nothing is in range).
    """

    t_s: float
    sonar: str
    x: float
    y: float
    heading: float
    range_m: float
    true_range_m: float


@dataclass(frozen=True)
class VehicleState:
    """Planar pose (m, rad), forward speed (m/s), altitude (m) and yaw rate (rad/s)."""

    x: float
    y: float
    yaw: float
    speed: float = 0.0
    altitude: float = 0.0
    yaw_rate: float = 0.0

    @property
    def pose(self) -> Pose:
        return Pose(self.x, self.y, self.yaw)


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
