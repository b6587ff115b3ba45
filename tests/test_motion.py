"""The derived quantities of the vehicle's motion, each from its one home
(``planning.motion``, ``VehicleConfig``): values by hand."""

import math

import pytest

from sonarnav.config import Config, turn_radius
from sonarnav.planning.motion import STOPPED_MPS, brake_reach_m, heading_tolerance

V = Config().vehicle


def test_brake_reach_is_the_body_radius_plus_half_a_cell_diagonal_or_the_buffer():
    assert brake_reach_m(0.27, 0.15) == 0.27 + 0.15 / math.sqrt(2.0)
    assert brake_reach_m(0.27, 0.15, 0.05) == pytest.approx(0.32)
    assert brake_reach_m(0.27, 0.15, 0.15) == brake_reach_m(0.27, 0.15)


def test_a_heading_within_half_a_sector_counts_as_reached():
    assert heading_tolerance(72) == pytest.approx(math.radians(2.5))
    assert heading_tolerance(4) == pytest.approx(math.pi / 4)
    assert 0 < STOPPED_MPS < 0.1 * V.max_speed_mps


def test_turn_radius_and_stop_and_yaw_time_of_the_vehicle():
    # 1.524 m/s at 60 °/s: r_t = v / ω; v² / a = 0.93 m is less
    assert V.turn_radius_m(V.max_speed_mps) == pytest.approx(1.524 / (math.pi / 3))
    assert turn_radius(2.0, 1.0, 1.0) == 4.0 and turn_radius(-1.0, 1.0, 1.0) == 0.0
    assert turn_radius(1.0, 2.0, math.inf) == 0.5
    # brake from 1.524 m/s at 2.5 m/s², then yaw 180° at 60 °/s
    assert V.stop_and_yaw_s(math.pi) == pytest.approx(1.524 / 2.5 + 3.0)
