"""Quadrotor kinematics at constant altitude (thesis §2.1, §4.2).

The vehicle flies along its nose: it yaws towards the commanded heading at no more than
ω_max (60 °/s), reaches the commanded forward speed with a finite acceleration, never
exceeds v_max (1.524 m/s) and can hover and yaw in place at zero speed. Altitude is held
by a proportional loop on the downward sonar's reading, disturbed by a random vertical
gust; the altitude error is recorded in the trace.
"""

from __future__ import annotations

import math

import numpy as np

from sonarnav.config import VehicleConfig
from sonarnav.geometry import angle_diff, wrap_angle
from sonarnav.types import Command, VehicleState


def step_planar(state: VehicleState, command: Command, dt: float,
                config: VehicleConfig) -> VehicleState:
    """Advance the planar motion by ``dt`` seconds under ``command``.

    Yaw moves towards ``command.heading`` by at most ω_max·dt (without overshoot); speed
    moves towards ``clip(command.speed, 0, v_max)`` by at most a_max·dt; the position
    advances along the mean yaw of the step at the mean speed of the step.
    """
    yaw_error = angle_diff(command.heading, state.yaw)
    max_turn = config.max_yaw_rate * dt
    yaw = wrap_angle(state.yaw + min(max(yaw_error, -max_turn), max_turn))
    target_speed = min(max(command.speed, 0.0), config.max_speed_mps)
    max_dv = config.max_accel_mps2 * dt
    speed = state.speed + min(max(target_speed - state.speed, -max_dv), max_dv)
    mean_yaw = state.yaw + 0.5 * angle_diff(yaw, state.yaw)
    distance = 0.5 * (state.speed + speed) * dt
    return VehicleState(
        x=state.x + distance * math.cos(mean_yaw),
        y=state.y + distance * math.sin(mean_yaw),
        yaw=yaw, speed=speed, altitude=state.altitude,
    )


def step_altitude(altitude: float, measured: float, dt: float, config: VehicleConfig,
                  rng: np.random.Generator) -> float:
    """Altitude-hold loop: ż = k (z_ref − z_measured) + w, with gust w ~ N(0, σ²) (m/s)."""
    gust = config.altitude_disturbance_mps * rng.standard_normal() if \
        config.altitude_disturbance_mps > 0 else 0.0
    climb = config.altitude_gain_per_s * (config.altitude_m - measured) + gust
    return altitude + climb * dt
