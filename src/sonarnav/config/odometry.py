"""``odometry``: the motion sensors the vehicle dead-reckons with (``sensing.odometry``):
optic flow and a gyro, as named presets or custom values."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from sonarnav.config.schema import ConfigError, check_ranges, param, register_group

ODOMETRY_PRESETS = ("perfect", "optical-flow", "poor", "custom")


@register_group("odometry", stored_default=False)
@dataclass(frozen=True)
class OdometryConfig:
    """The motion sensors the vehicle dead-reckons with (module docstring). The numbers
    below are those of ``custom``; a named preset sets them all (``PRESET_VALUES``)."""

    preset: str = param("optical-flow", "", "the sensors: perfect, optical-flow (a "
                        "PX4Flow/PMW3901-class flow sensor and a MEMS gyro), poor, or custom "
                        "(the values below)", choices=ODOMETRY_PRESETS)
    velocity_noise_frac: float = param(0.05, "", "custom: σ of the flow velocity noise as "
                                       "a share of speed", 0, 1)
    velocity_noise_floor_mps: float = param(0.02, "m/s", "custom: σ of the flow velocity "
                                            "noise at hover", 0, 1)
    scale_error_frac: float = param(0.02, "", "custom: the flow's scale factor is 1 ± up "
                                    "to this (uniform, once per flight)", 0, 0.5)
    gyro_bias_deg_s: float = param(0.05, "deg/s", "custom: σ of the gyro's yaw-rate bias "
                                   "at take-off (0.05 °/s drifts 3 °/min)", 0, 10)
    gyro_walk_deg_s_sqrt_s: float = param(0.002, "deg/s/√s", "custom: random walk of the "
                                          "gyro bias", 0, 1)
    gyro_noise_deg_s: float = param(0.1, "deg/s", "custom: σ of the gyro's white noise "
                                    "per sample", 0, 10)
    slip_rate_hz: float = param(0.0, "1/s", "custom: mean rate of flow slips (texture-less "
                                "floor, Poisson)", 0, 10)
    slip_s: float = param(0.5, "s", "custom: length of one slip", 0, 60)
    slip_mps: float = param(0.3, "m/s", "custom: velocity error during a slip", 0, 10)

    def __post_init__(self) -> None:
        check_ranges(self)
        if self.preset != "custom":
            given = [f.name for f in dataclasses.fields(self) if f.name != "preset"
                     and getattr(self, f.name) != getattr(OdometryConfig, f.name)]
            if given:
                raise ConfigError(f"odometry.{given[0]} is set but odometry.preset is "
                                  f"{self.preset!r}, which sets it; set odometry.preset="
                                  "custom to give your own values")

    def values(self) -> OdometryConfig:
        """The group with the values its preset stands for (``custom``: itself)."""
        if self.preset == "custom":
            return self
        return dataclasses.replace(OdometryConfig(preset="custom"),
                                   **PRESET_VALUES[self.preset])


# Where each comes from: docs/concepts/localization.md ("Odometry presets").
PRESET_VALUES: dict[str, dict[str, Any]] = {
    "perfect": {"velocity_noise_frac": 0.0, "velocity_noise_floor_mps": 0.0,
                "scale_error_frac": 0.0, "gyro_bias_deg_s": 0.0,
                "gyro_walk_deg_s_sqrt_s": 0.0, "gyro_noise_deg_s": 0.0,
                "slip_rate_hz": 0.0},
    "optical-flow": {"velocity_noise_frac": 0.05, "velocity_noise_floor_mps": 0.02,
                     "scale_error_frac": 0.02, "gyro_bias_deg_s": 0.05,
                     "gyro_walk_deg_s_sqrt_s": 0.002, "gyro_noise_deg_s": 0.1,
                     "slip_rate_hz": 0.0},
    "poor": {"velocity_noise_frac": 0.10, "velocity_noise_floor_mps": 0.05,
             "scale_error_frac": 0.05, "gyro_bias_deg_s": 0.1,
             "gyro_walk_deg_s_sqrt_s": 0.005, "gyro_noise_deg_s": 0.3,
             "slip_rate_hz": 0.05, "slip_s": 0.5, "slip_mps": 0.3},
}
