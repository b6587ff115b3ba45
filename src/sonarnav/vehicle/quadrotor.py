"""Quadrotor kinematics at constant altitude (thesis §2.1, §4.2).

The vehicle flies along its nose: it yaws towards the commanded heading at no more than
ω_max (60 °/s) with a finite yaw acceleration, reaches the commanded forward speed with
a horizontal acceleration (along-track and centripetal together) of at most a_max, never
exceeds v_max (1.524 m/s) and can hover and yaw in place at zero speed. Altitude is held
by a proportional loop on the downward sonar's reading, disturbed by a random vertical
gust; the altitude error is recorded in the trace.
"""

from __future__ import annotations

import math

import numpy as np

from sonarnav import detmath
from sonarnav.config import VehicleConfig
from sonarnav.geometry import angle_diff as angle_diff_py
from sonarnav.geometry import wrap_angle
from sonarnav.jit import TWO_PI, angle_diff, kernel
from sonarnav.types import Command, VehicleState


def step_planar(state: VehicleState, command: Command, dt: float, config: VehicleConfig,
                altitude: float | None = None) -> VehicleState:
    """Advance the planar motion by ``dt`` seconds under ``command``; the new state has
    ``altitude`` (m), or the old one's.

    Yaw: the rate ω moves by at most α_max·dt towards the fastest rate that can still
    stop at ``command.heading`` without overshoot, sign(e)·min(ω_max, √(2·α_max·|e|),
    |e|/dt) for a heading error e. Tilt: the horizontal acceleration — along-track
    dv/dt and across-track v·ω — stays within a_max: |ω| ≤ a_max / v, and the speed
    moves towards ``clip(command.speed, 0, v_max)`` by at most √(a_max² − (v·ω)²)·dt.
    The position advances along the mean yaw of the step at the mean speed of the step.
    Compiled (``planar_step``); the same bits as :func:`step_planar_reference`.
    """
    x, y, yaw, speed, w = planar_step(
        state.x, state.y, state.yaw, state.speed, state.yaw_rate, float(command.heading),
        float(command.speed), dt, config.max_yaw_rate, config.max_yaw_accel,
        config.max_accel_mps2, config.max_speed_mps)
    return VehicleState(x, y, yaw, speed, state.altitude if altitude is None else altitude, w)


@kernel
def planar_step(x: float, y: float, yaw: float, speed: float, yaw_rate: float,
                heading: float, speed_command: float, dt: float, max_yaw_rate: float,
                alpha: float, a_max: float, v_max: float) -> tuple[float, float, float,
                                                                   float, float]:
    """:func:`step_planar` on plain floats: the new ``(x, y, yaw, speed, yaw_rate)``."""
    e = angle_diff(heading, yaw)
    w_goal = math.copysign(min(max_yaw_rate, math.sqrt(2.0 * alpha * abs(e)), abs(e) / dt), e)
    w = yaw_rate + min(max(w_goal - yaw_rate, -alpha * dt), alpha * dt)
    if abs(w) * speed > a_max:
        w = math.copysign(a_max / speed, w)
    new_yaw = math.pi - (math.pi - (yaw + w * dt)) % TWO_PI
    along = math.sqrt(max(a_max * a_max - (speed * w) * (speed * w), 0.0))
    target_speed = min(max(speed_command, 0.0), v_max)
    new_speed = speed + min(max(target_speed - speed, -along * dt), along * dt)
    mean_yaw = yaw + 0.5 * angle_diff(new_yaw, yaw)
    distance = 0.5 * (speed + new_speed) * dt
    return (x + distance * detmath.cos(mean_yaw), y + distance * detmath.sin(mean_yaw), new_yaw,
            new_speed, w)


def step_planar_reference(state: VehicleState, command: Command, dt: float,
                          config: VehicleConfig) -> VehicleState:
    """:func:`step_planar` in plain Python, line by line: the oracle of ``planar_step``."""
    e = angle_diff_py(command.heading, state.yaw)
    alpha, a_max = config.max_yaw_accel, config.max_accel_mps2
    w_goal = math.copysign(min(config.max_yaw_rate, math.sqrt(2.0 * alpha * abs(e)),
                               abs(e) / dt), e)
    w = state.yaw_rate + min(max(w_goal - state.yaw_rate, -alpha * dt), alpha * dt)
    if abs(w) * state.speed > a_max:
        w = math.copysign(a_max / state.speed, w)
    yaw = wrap_angle(state.yaw + w * dt)
    across = state.speed * w
    along = math.sqrt(max(a_max * a_max - across * across, 0.0))
    target_speed = min(max(command.speed, 0.0), config.max_speed_mps)
    speed = state.speed + min(max(target_speed - state.speed, -along * dt), along * dt)
    mean_yaw = state.yaw + 0.5 * angle_diff_py(yaw, state.yaw)
    distance = 0.5 * (state.speed + speed) * dt
    return VehicleState(
        x=state.x + distance * detmath.cos(mean_yaw),
        y=state.y + distance * detmath.sin(mean_yaw),
        yaw=yaw, speed=speed, altitude=state.altitude, yaw_rate=w,
    )


def step_altitude(altitude: float, measured: float, dt: float, config: VehicleConfig,
                  rng: np.random.Generator) -> float:
    """Altitude-hold loop: ż = k (z_ref − z_measured) + w, with gust w ~ N(0, σ²) (m/s)."""
    gust = config.altitude_disturbance_mps * rng.standard_normal() if \
        config.altitude_disturbance_mps > 0 else 0.0
    climb = config.altitude_gain_per_s * (config.altitude_m - measured) + gust
    return altitude + climb * dt
