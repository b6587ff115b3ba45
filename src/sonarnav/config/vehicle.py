"""``vehicle``: the AscTec Hummingbird at constant altitude (thesis §2.1, §4.2), and what its
limits imply: the turn radius r_t and the time of a stop-and-yaw manoeuvre."""

from __future__ import annotations

import math
from dataclasses import dataclass

from sonarnav.config.schema import check_ranges, param, register_group


def turn_radius(speed_mps: float, max_yaw_rate: float, max_accel_mps2: float) -> float:
    """r_t (m), the tightest turn at forward speed v (m/s): v / ω_max (thesis §4.2, rad/s),
    or v² / a_max (m/s²) where the acceleration limit binds first (not at the defaults)."""
    v = max(speed_mps, 0.0)
    return max(v / max_yaw_rate, v * v / max_accel_mps2)


@register_group("vehicle")
@dataclass(frozen=True)
class VehicleConfig:
    """AscTec Hummingbird at constant altitude (thesis §2.1, §4.2)."""

    max_speed_mps: float = param(1.524, "m/s", "maximum forward speed: 5 ft/s (thesis §4.2)",
                                 0, 20, open_lo=True)
    max_yaw_rate_deg_s: float = param(60.0, "deg/s", "maximum yaw rate (thesis §4.2)",
                                      0, 720, open_lo=True)
    # thesis silent; ≈ 15° of tilt, well within a Hummingbird
    max_accel_mps2: float = param(2.5, "m/s²", "bound on the whole horizontal acceleration, "
                                  "along-track and v·ω across (thesis silent)", 0.05, 50)
    max_yaw_accel_deg_s2: float = param(360.0, "deg/s²", "maximum yaw acceleration: 60 °/s "
                                        "reached in 1/6 s (thesis silent)", 1, 36000)
    radius_m: float = param(0.27, "m", "body radius r_quadrotor (Hummingbird span ≈ 0.54 m)",
                            0.01, 5)
    altitude_m: float = param(1.0, "m", "altitude held after take-off (thesis silent)",
                              0.2, 6)
    altitude_gain_per_s: float = param(2.0, "1/s", "P gain of the altitude-hold loop",
                                       0, 100, open_lo=True)
    altitude_disturbance_mps: float = param(0.05, "m/s", "std of vertical gust velocity",
                                            0, 5)

    def __post_init__(self) -> None:
        check_ranges(self)

    @property
    def max_yaw_rate(self) -> float:
        """Maximum yaw rate ω_max (rad/s)."""
        return math.radians(self.max_yaw_rate_deg_s)

    @property
    def max_yaw_accel(self) -> float:
        """Maximum yaw acceleration (rad/s²)."""
        return math.radians(self.max_yaw_accel_deg_s2)

    def turn_radius_m(self, speed_mps: float) -> float:
        """r_t (m), the tightest turn at forward speed v (m/s): v / ω_max (thesis §4.2),
        or v² / a_max where the acceleration limit binds first (not at the defaults)."""
        return turn_radius(speed_mps, self.max_yaw_rate, self.max_accel_mps2)

    def stop_and_yaw_s(self, yaw_rad: float) -> float:
        """Time (s) to brake from v_max at a_max, then yaw ``yaw_rad`` (rad) in place at
        ω_max: v_max / a_max + yaw / ω_max (the trapped manoeuvre of §4.2 yaws π)."""
        return self.max_speed_mps / self.max_accel_mps2 + yaw_rad / self.max_yaw_rate
