import math

import numpy as np
import pytest

from sonarnav.geometry import (
    GridGeometry,
    Pose,
    angle_diff,
    sector_angle,
    sector_delta,
    sector_of,
    wrap_angle,
)


def test_wrap_angle_interval_is_half_open_at_minus_pi():
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert np.allclose(wrap_angle(np.array([0.0, 2 * math.pi, -2.5 * math.pi])),
                       [0.0, 0.0, -0.5 * math.pi])


def test_angle_diff_takes_the_short_way_round():
    assert angle_diff(math.radians(10), math.radians(350)) == pytest.approx(math.radians(20))
    assert angle_diff(math.radians(350), math.radians(10)) == pytest.approx(math.radians(-20))


def test_sector_of_uses_centred_sectors_and_wraps():
    # 72 sectors of 5°: sector k is centred on 5k degrees.
    assert sector_of(math.radians(2.4), 72) == 0
    assert sector_of(math.radians(2.6), 72) == 1
    assert sector_of(math.radians(-2.4), 72) == 0
    assert sector_of(math.radians(-2.6), 72) == 71
    assert sector_of(math.radians(180), 72) == 36
    assert list(sector_of(np.radians([90.0, -90.0]), 72)) == [18, 54]
    assert sector_angle(54, 72) == pytest.approx(math.radians(-90))


def test_sector_delta_eq_4_21_across_the_wrap():
    # Δ(c1, c2) = min{|c1 − c2|, |c1 − c2 − K|, |c1 − c2 + K|}, K = 72
    assert sector_delta(70, 2, 72) == 4          # 70 → 71 → 0 → 1 → 2
    assert sector_delta(2, 70, 72) == 4
    assert sector_delta(0, 36, 72) == 36         # opposite directions
    assert sector_delta(10, 10, 72) == 0
    assert sector_delta(71.5, 0.5, 72) == pytest.approx(1.0)   # fractional θ/α
    assert np.allclose(sector_delta(np.array([0, 35, 71]), 1, 72), [1, 34, 2])


def test_pose_validates_and_wraps():
    assert Pose(0, 0, 3 * math.pi).yaw == pytest.approx(math.pi)
    with pytest.raises(ValueError, match="Pose.x"):
        Pose(float("nan"), 0.0)
    assert Pose(1, 1).bearing_to((1, 2)) == pytest.approx(math.pi / 2)
    assert Pose(0, 0).distance_to((3, 4)) == pytest.approx(5.0)


def test_grid_geometry_lower_left_origin_and_cell_centres():
    g = GridGeometry(origin_x=-1.0, origin_y=2.0, resolution=0.5, width=4, height=3)
    assert g.shape == (3, 4)
    assert g.extent == (-1.0, 1.0, 2.0, 3.5)
    assert g.world_to_cell(-0.99, 2.01) == (0, 0)          # lower-left cell
    assert g.world_to_cell(0.9, 3.4) == (3, 2)             # upper-right cell
    assert g.cell_to_world(0, 0) == pytest.approx((-0.75, 2.25))
    ix, iy = g.world_to_cell(np.array([-1.0, 0.0]), np.array([2.0, 3.0]))
    assert list(ix) == [0, 2] and list(iy) == [0, 2]
    assert bool(g.contains_cell(3, 2)) and not bool(g.contains_cell(4, 0))
    assert not bool(g.contains_point(1.0, 2.5))            # upper edge is exclusive


def test_grid_geometry_covering_and_errors():
    g = GridGeometry.covering(0.0, 0.0, 10.0, 4.9, 0.15)
    assert (g.width, g.height) == (67, 33)
    with pytest.raises(ValueError, match="resolution"):
        GridGeometry(0, 0, -0.1, 3, 3)
    with pytest.raises(ValueError, match="at least 1 x 1"):
        GridGeometry(0, 0, 0.1, 0, 3)
