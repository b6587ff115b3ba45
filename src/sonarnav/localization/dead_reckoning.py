"""Dead reckoning: the pose integrated from the odometry alone (thesis §2.1, "position
from dead reckoning (IMU + optic flow)").

The estimate is the state (x, y, ψ, b, k) — position (m), yaw (rad), the gyro's bias b
(rad/s) and k, the correction of the optic flow's scale (velocity = k × flow) — with its
5 × 5 covariance P, an extended
Kalman filter's prediction:

* ψ ← ψ + (ω − b)·dt;  (x, y) ← (x, y) + k·R(ψ + ½(ω − b)dt)·(v_f, v_l)·dt
  (``localization.kernels.dead_reckon``);
* P ← F P Fᵀ + G Q Gᵀ, where Q holds the variances of the flow velocities
  ((``velocity_noise_frac``·v)² + floor²), the gyro's white noise and the bias's walk
  over the step, from the sensors' specification (``odometry``, what a data sheet says,
  not the draws the simulator made); b starts at 0 with σ ``gyro_bias_deg_s``, k at 1
  with the σ of a scale error uniform in ±``scale_error_frac``.

Nothing corrects the estimate here: its error grows with the flight. The bias and the
scale are in the state so that a correction (``nn_correction``) can learn them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from sonarnav.config import Config
from sonarnav.localization.base import estimator
from sonarnav.localization.kernels import STATE, dead_reckon
from sonarnav.types import OdometrySample, Reading, VehicleState

START_YAW_SIGMA = math.radians(0.01)   # the start pose is known: P starts (almost) at zero
START_XY_SIGMA = 0.001


@estimator("dead-reckoning")
class DeadReckoning:
    """The odometry integrated, with its covariance (module docstring)."""

    name = "dead-reckoning"

    def __init__(self, config: Config) -> None:
        self.sensors = config.odometry.values()
        self.mean = np.zeros(STATE)
        self.P = np.zeros((STATE, STATE))
        self._speed = self._yaw_rate = 0.0
        self._altitude = 0.0

    def reset(self, rng: np.random.Generator, start: VehicleState) -> None:
        self.mean = np.array([start.x, start.y, start.yaw, 0.0, 1.0])
        bias_sigma = max(math.radians(self.sensors.gyro_bias_deg_s), 1e-6)
        scale_sigma = max(self.sensors.scale_error_frac / math.sqrt(3.0), 1e-6)
        self.P = np.diag([START_XY_SIGMA * START_XY_SIGMA, START_XY_SIGMA * START_XY_SIGMA,
                          START_YAW_SIGMA * START_YAW_SIGMA, bias_sigma * bias_sigma,
                          scale_sigma * scale_sigma])
        self._speed, self._yaw_rate, self._altitude = start.speed, start.yaw_rate, start.altitude

    def predict(self, sample: OdometrySample) -> None:
        s = self.sensors
        sv = s.velocity_noise_frac * sample.forward_mps
        var_v = sv * sv + s.velocity_noise_floor_mps * s.velocity_noise_floor_mps
        sw, walk = math.radians(s.gyro_noise_deg_s), math.radians(s.gyro_walk_deg_s_sqrt_s)
        var_w, var_walk = sw * sw, walk * walk * sample.dt_s
        dead_reckon(self.mean, self.P, sample.forward_mps, sample.left_mps,
                    sample.yaw_rate, sample.dt_s, var_v, var_w, var_walk)
        self._speed = sample.forward_mps * float(self.mean[4])
        self._yaw_rate = sample.yaw_rate - float(self.mean[3])

    def correct(self, readings: Sequence[Reading], grid) -> None:
        """Dead reckoning corrects nothing."""

    def hold_altitude(self, altitude_m: float) -> None:
        """The altitude the downward sonar measured (m): part of the state it reports."""
        self._altitude = altitude_m

    @property
    def state(self) -> VehicleState:
        x, y, yaw = (float(v) for v in self.mean[:3])
        return VehicleState(x, y, yaw, self._speed, self._altitude, self._yaw_rate)

    @property
    def covariance(self) -> np.ndarray:
        return self.P[:3, :3].copy()
