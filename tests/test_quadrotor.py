import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sonarnav.config import VehicleConfig
from sonarnav.planning.base import cruise_speed
from sonarnav.types import Command, VehicleState
from sonarnav.vehicle.quadrotor import step_altitude, step_planar

V = VehicleConfig()


def test_yaw_rate_ramps_at_the_yaw_acceleration_then_holds_its_limit():
    alpha, w_max = V.max_yaw_accel, V.max_yaw_rate            # 2π rad/s², π/3 rad/s
    s = step_planar(VehicleState(0, 0, 0.0), Command(math.pi / 2, 0), 0.1, V)
    assert s.yaw_rate == pytest.approx(alpha * 0.1)             # 0.628 rad/s after 0.1 s
    assert s.yaw == pytest.approx(alpha * 0.1 * 0.1)
    s = step_planar(s, Command(math.pi / 2, 0), 0.1, V)
    assert s.yaw_rate == pytest.approx(w_max)                   # 1.257 capped at 1.047
    assert s.yaw == pytest.approx(0.1 * (alpha * 0.1 + w_max))


def test_yaw_reaches_a_small_error_without_overshoot():
    s = step_planar(VehicleState(0, 0, 0.0), Command(math.radians(2), 0), 0.1, V)
    assert s.yaw == pytest.approx(math.radians(2))              # e/dt = 0.35 < α·dt
    s = step_planar(s, Command(math.radians(2), 0), 0.1, V)
    assert s.yaw == pytest.approx(math.radians(2)) and s.yaw_rate == 0.0


def test_yaw_rate_brakes_before_the_heading():
    # turning at ω_max with 0.05 rad to go: the fastest rate that can still stop is
    # √(2·α·0.05) = 0.79 rad/s, approached at α·dt = 0.063 rad/s per 10 ms tick
    s = VehicleState(0, 0, 0.0, yaw_rate=V.max_yaw_rate)
    s = step_planar(s, Command(0.05, 0), 0.01, V)
    assert s.yaw_rate == pytest.approx(V.max_yaw_rate - V.max_yaw_accel * 0.01)


def test_hover_and_yaw_in_place():
    s = VehicleState(1.0, 2.0, 0.0)
    for _ in range(33):
        s = step_planar(s, Command(heading=math.pi, speed=0.0), 0.1, V)
    assert (s.x, s.y) == (1.0, 2.0)
    # 180° at 60°/s takes 3 s, plus ω_max/α = 1/6 s of ramping up and down
    assert abs(s.yaw) == pytest.approx(math.pi)


def test_turning_leaves_less_acceleration_for_braking():
    # at 1.5 m/s and ω_max the centripetal acceleration is 1.5·π/3 = 1.571 m/s²; of the
    # 2.5 m/s² the vehicle can tilt for, √(2.5² − 1.571²) = 1.945 m/s² are left to brake
    s = VehicleState(0, 0, 0.0, speed=1.5, yaw_rate=V.max_yaw_rate)
    s = step_planar(s, Command(1.0, 0.0), 0.01, V)
    assert s.yaw_rate == pytest.approx(V.max_yaw_rate)
    assert s.speed == pytest.approx(1.5 - math.sqrt(2.5**2 - (1.5 * math.pi / 3) ** 2) * 0.01)


def test_the_turn_rate_is_held_to_the_acceleration_limit_at_speed():
    v = VehicleConfig(max_accel_mps2=1.0)
    s = VehicleState(0, 0, 0.0, speed=1.5, yaw_rate=0.66)
    s = step_planar(s, Command(1.0, 1.5), 0.01, v)
    assert s.yaw_rate == pytest.approx(1.0 / 1.5)               # v·ω = a_max
    assert s.speed == pytest.approx(1.5)                        # nothing left along-track
    assert v.turn_radius_m(1.5) == pytest.approx(1.5**2 / 1.0)
    assert V.turn_radius_m(1.5) == pytest.approx(1.5 / V.max_yaw_rate)


@given(commands=st.lists(st.tuples(st.floats(-math.pi, math.pi), st.floats(0.0, 3.0)),
                         min_size=1, max_size=60))
def test_no_tick_exceeds_the_tilt_or_the_yaw_limits(commands):
    dt, a, s = 0.01, V.max_accel_mps2, VehicleState(0, 0, 0.0)
    for heading, speed in commands:
        for _ in range(10):
            new = step_planar(s, Command(heading, speed), dt, V)
            along = (new.speed - s.speed) / dt
            assert along**2 + (s.speed * new.yaw_rate) ** 2 <= a**2 * (1 + 1e-9)
            assert abs(new.yaw_rate - s.yaw_rate) <= V.max_yaw_accel * dt * (1 + 1e-9)
            assert abs(new.yaw_rate) <= V.max_yaw_rate * (1 + 1e-12)
            assert 0.0 <= new.speed <= V.max_speed_mps
            s = new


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
