import math

import numpy as np
import pytest

from sonarnav.config import VehicleConfig
from sonarnav.planning.base import cruise_speed
from sonarnav.types import Command
from sonarnav.vehicle.quadrotor import VehicleState, step_altitude, step_planar

V = VehicleConfig()


def test_yaw_rate_is_limited_and_does_not_overshoot():
    s = VehicleState(0, 0, 0.0)
    s = step_planar(s, Command(heading=math.pi / 2, speed=0), 0.1, V)
    assert s.yaw == pytest.approx(V.max_yaw_rate * 0.1)          # 6° in 0.1 s
    s = step_planar(VehicleState(0, 0, 0.0), Command(math.radians(2), 0), 0.1, V)
    assert s.yaw == pytest.approx(math.radians(2))               # reached, no overshoot


def test_hover_and_yaw_in_place():
    s = VehicleState(1.0, 2.0, 0.0)
    for _ in range(30):
        s = step_planar(s, Command(heading=math.pi, speed=0.0), 0.1, V)
    assert (s.x, s.y) == (1.0, 2.0)
    assert abs(s.yaw) == pytest.approx(math.pi)                  # 180° in 3 s at 60°/s


def test_speed_is_limited_by_acceleration_and_max_speed():
    v = VehicleConfig(max_accel_mps2=1.0)
    s = VehicleState(0, 0, 0.0)
    s = step_planar(s, Command(0.0, 10.0), 0.5, v)
    assert s.speed == pytest.approx(0.5)                         # 1 m/s² for 0.5 s
    # mean speed over the step times dt: 0.5 * (0 + 0.5) * 0.5
    assert s.x == pytest.approx(0.125)
    for _ in range(10):
        s = step_planar(s, Command(0.0, 10.0), 0.5, v)
    assert s.speed == pytest.approx(v.max_speed_mps)


def test_cruise_speed_slows_with_heading_error_and_hovers_beyond_90_degrees():
    assert cruise_speed(0.0, 0.0, 1.5) == pytest.approx(1.5)
    assert cruise_speed(math.radians(60), 0.0, 1.5) == pytest.approx(0.75)
    assert cruise_speed(math.radians(120), 0.0, 1.5) == 0.0


def test_altitude_hold_converges_without_disturbance():
    cfg = VehicleConfig(altitude_disturbance_mps=0.0)
    rng = np.random.default_rng(0)
    z = 0.5
    for _ in range(500):
        z = step_altitude(z, z, 0.01, cfg, rng)
    # ż = k (z_ref − z): after 5 s, error shrinks by about exp(−k·5) = exp(−10)
    assert abs(z - cfg.altitude_m) < 0.5 * math.exp(-9)
