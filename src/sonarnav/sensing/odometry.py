"""The motion sensors: optic flow (body velocity) and a MEMS gyro (yaw rate), fed from the
true motion by the simulator (thesis §2.1: "position from dead reckoning (IMU + optic
flow)"; chapter 6: "the odometry error").

Per sample of ``dt`` seconds (every physics tick), with the true forward speed v (m/s,
the tick's mean) and yaw rate ω (rad/s):

* optic flow: forward = s·v + n_f, left = n_l, where s = 1 + u is the flow's scale factor
  (u uniform in ±``scale_error_frac``, drawn once per flight: the height and the floor's
  texture set it) and n_f, n_l are Gaussian with σ = √((``velocity_noise_frac``·v)² +
  ``velocity_noise_floor_mps``²); during a slip burst (Poisson, ``slip_rate_hz``, each
  ``slip_s`` long) the flow loses the floor and both axes carry an extra error of
  ``slip_mps`` in a random direction;
* gyro: ω + b + n_g, with n_g Gaussian (σ ``gyro_noise_deg_s``) and a bias b drawn at the
  start (σ ``gyro_bias_deg_s``: a yaw drift of 60·b degrees per minute) that walks by
  σ = ``gyro_walk_deg_s_sqrt_s``·√dt per sample.

``odometry.preset`` names the three sets the documentation explains (``perfect``,
``optical-flow``, ``poor``; ``custom`` takes the group's own values:
``config.odometry``). Randomness comes
only from the generator given to ``reset``: the simulator spawns it from the episode's,
after the planner's and the faults', so the other streams are unchanged.
"""

from __future__ import annotations

import math

import numpy as np

from sonarnav import detmath
from sonarnav.config import OdometryConfig
from sonarnav.geometry import angle_diff
from sonarnav.types import OdometrySample, VehicleState


class Odometry:
    """The motion sensors of one flight (module docstring): ``reset`` at take-off, then
    ``sample`` once per physics tick."""

    def __init__(self, config: OdometryConfig) -> None:
        self.values = config.values()
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        """Start a flight: draw the scale factor and the gyro bias from ``rng``."""
        c = self.values
        self.rng = rng
        self.scale = 1.0 + c.scale_error_frac * (2.0 * rng.random() - 1.0)
        self.bias = math.radians(c.gyro_bias_deg_s) * rng.standard_normal()   # rad/s
        self.slip_end_s, self.slip_dir = -math.inf, 0.0
        self.next_slip_s = self._gap(0.0)

    def _gap(self, after_s: float) -> float:
        rate = self.values.slip_rate_hz
        return after_s + self.rng.exponential(1.0 / rate) if rate > 0 else math.inf

    def sample(self, before: VehicleState, after: VehicleState, t_s: float,
               dt_s: float) -> OdometrySample:
        """What the sensors measure of the tick from ``before`` to ``after`` (true
        states), ending at ``t_s`` (s), ``dt_s`` (s) long."""
        c, rng = self.values, self.rng
        v = 0.5 * (before.speed + after.speed)
        w = angle_diff(after.yaw, before.yaw) / dt_s
        n_f, n_l, n_g, n_b = rng.standard_normal(4)
        sigma = math.sqrt(c.velocity_noise_frac * v * c.velocity_noise_frac * v
                          + c.velocity_noise_floor_mps * c.velocity_noise_floor_mps)
        forward = self.scale * v + sigma * n_f
        left = sigma * n_l
        while t_s >= self.next_slip_s:
            self.slip_end_s = self.next_slip_s + c.slip_s
            self.slip_dir = 2.0 * math.pi * rng.random()
            self.next_slip_s = self._gap(self.slip_end_s)
        if t_s < self.slip_end_s:
            forward += c.slip_mps * detmath.cos(self.slip_dir)
            left += c.slip_mps * detmath.sin(self.slip_dir)
        self.bias += math.radians(c.gyro_walk_deg_s_sqrt_s) * math.sqrt(dt_s) * n_b
        yaw_rate = w + self.bias + math.radians(c.gyro_noise_deg_s) * n_g
        return OdometrySample(t_s, dt_s, float(forward), float(left), float(yaw_rate))
