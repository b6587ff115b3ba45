"""``sonarnav.mavlink.frames``: MAVLink's NED/FRD against REP 103's ENU/FLU, in closed
form: quarter turns land where a compass says, and every conversion undoes its inverse."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from sonarnav.mavlink import frames

finite = st.floats(-1e4, 1e4, allow_nan=False)
angle = st.floats(-math.pi, math.pi, allow_nan=False)


def close(a, b, tol=1e-12):
    return abs(math.remainder(a - b, 2 * math.pi)) <= tol


def test_axes_swap_and_up_is_minus_down():
    # 1 m east, 2 m north, 3 m up is 2 m north, 1 m east, −3 m down
    assert frames.enu_to_ned(1.0, 2.0, 3.0) == (2.0, 1.0, -3.0)
    assert frames.ned_to_enu(2.0, 1.0, -3.0) == (1.0, 2.0, 3.0)


@pytest.mark.parametrize(("enu", "ned"), [
    (0.0, math.pi / 2),            # facing east
    (math.pi / 2, 0.0),            # facing north
    (math.pi, -math.pi / 2),       # facing west
    (-math.pi / 2, math.pi),       # facing south: +π, the (−π, π] end
])
def test_quarter_turns_of_yaw(enu, ned):
    assert close(frames.yaw_enu_to_ned(enu), ned)
    assert close(frames.yaw_ned_to_enu(ned), enu)
    assert -math.pi < frames.yaw_enu_to_ned(enu) <= math.pi


def test_turning_left_is_a_negative_rate_about_down():
    assert frames.rate_flu_to_frd(0.5) == -0.5 and frames.rate_frd_to_flu(-0.5) == 0.5
    assert frames.flu_to_frd(1.0, 2.0, 3.0) == (1.0, -2.0, -3.0)
    assert frames.frd_to_flu(1.0, -2.0, -3.0) == (1.0, 2.0, 3.0)


def test_velocity_along_a_heading():
    n, e = frames.velocity_along(0.0, 2.0)           # east
    assert (n, e) == pytest.approx((0.0, 2.0), abs=1e-15)
    n, e = frames.velocity_along(math.pi / 2, 2.0)   # north
    assert (n, e) == pytest.approx((2.0, 0.0), abs=1e-15)
    # flying north-west at 1 m/s, nose north-west: all of it is forward
    yaw = 3 * math.pi / 4
    n, e = frames.velocity_along(yaw, 1.0)
    assert frames.forward_speed(n, e, frames.yaw_enu_to_ned(yaw)) == pytest.approx(1.0, 1e-15)


@pytest.mark.parametrize(("bearing", "q"), [
    (0.0, (1.0, 0.0, 0.0, 0.0)),
    (math.pi / 2, (math.sqrt(0.5), 0.0, 0.0, -math.sqrt(0.5))),    # left: −90° in FRD
    (-math.pi / 2, (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))),    # right: +90° in FRD
])
def test_sonar_bearing_quaternions(bearing, q):
    assert frames.bearing_to_quaternion(bearing) == pytest.approx(q, abs=1e-15)
    assert close(frames.quaternion_to_bearing(q), bearing, 1e-15)
    assert close(frames.orientation_bearing(frames.ROTATION_CUSTOM, q), bearing, 1e-15)


def test_fixed_orientations():
    assert frames.orientation_bearing(frames.ROTATION_NONE) == 0.0
    assert close(frames.orientation_bearing(2), -math.pi / 2)        # YAW_90: right
    assert close(frames.orientation_bearing(6), math.pi / 2)         # YAW_270: left
    assert math.isnan(frames.orientation_bearing(frames.ROTATION_PITCH_270))
    assert math.isnan(frames.quaternion_to_bearing((0.0, 0.0, 0.0, 0.0)))


def test_an_unnormalised_quaternion_gives_the_same_bearing():
    w, x, y, z = frames.bearing_to_quaternion(1.0)
    assert close(frames.quaternion_to_bearing((3 * w, 3 * x, 3 * y, 3 * z)), 1.0, 1e-14)


@given(finite, finite, finite)
def test_positions_round_trip_exactly(x, y, z):
    assert frames.ned_to_enu(*frames.enu_to_ned(x, y, z)) == (x, y, z)
    assert frames.frd_to_flu(*frames.flu_to_frd(x, y, z)) == (x, y, z)


@given(angle)
def test_yaw_round_trips(yaw):
    assert close(frames.yaw_ned_to_enu(frames.yaw_enu_to_ned(yaw)), yaw, 1e-15)


@given(angle)
def test_bearing_round_trips(bearing):
    q = frames.bearing_to_quaternion(bearing)
    assert sum(c * c for c in q) == pytest.approx(1.0, abs=1e-15)
    assert close(frames.quaternion_to_bearing(q), bearing, 1e-14)


@given(angle, st.floats(0, 10))
def test_forward_speed_of_a_nose_aligned_velocity(yaw, speed):
    n, e = frames.velocity_along(yaw, speed)
    assert frames.forward_speed(n, e, frames.yaw_enu_to_ned(yaw)) == pytest.approx(
        speed, abs=1e-14)
