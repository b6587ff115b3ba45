"""The relative pose error (``sim.metrics.relative_pose_error``) against closed forms."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from sonarnav.sim.metrics import relative_pose_error


def _trace(x, y, yaw, ex, ey, eyaw):
    return SimpleNamespace(x=np.asarray(x, float), y=np.asarray(y, float),
                           yaw=np.asarray(yaw, float), est_x=np.asarray(ex, float),
                           est_y=np.asarray(ey, float), est_yaw=np.asarray(eyaw, float))


def test_a_rigid_offset_of_the_estimate_has_no_relative_error():
    t = np.linspace(0.0, 10.0, 201)
    x, y, yaw = t, 0.5 * np.sin(t), np.arctan2(0.5 * np.cos(t), 1.0)
    a, ox, oy = 0.3, 2.0, -1.0                  # the estimate: truth rotated and shifted
    ex, ey = ox + math.cos(a) * x - math.sin(a) * y, oy + math.sin(a) * x + math.cos(a) * y
    errors = relative_pose_error(_trace(x, y, yaw, ex, ey, yaw + a), 1.0)
    assert len(errors) == 201 and np.isfinite(errors).sum() > 150
    np.testing.assert_allclose(errors[np.isfinite(errors)], 0.0, atol=1e-12)


@pytest.mark.parametrize("scale", [0.9, 1.05])
def test_a_scale_error_on_a_straight_flight_gives_its_share_of_each_stretch(scale):
    x = np.linspace(0.0, 5.0, 51)               # 0.1 m samples: stretches of exactly 1 m
    zeros = np.zeros_like(x)
    errors = relative_pose_error(_trace(x, zeros, zeros, scale * x, zeros, zeros), 1.0)
    assert np.isfinite(errors[:41]).all() and np.isnan(errors[41:]).all()  # 1 m further on
    np.testing.assert_allclose(errors[:41], abs(1.0 - scale) * 1.0, rtol=1e-9)


def test_a_yaw_error_turns_the_believed_motion():
    """Believed heading off by 0.1 rad, believed motion the same in the world frame: the
    motion in the believed body frame is turned by 0.1 rad, |Δ| = 2·sin(0.05)·1 m."""
    x = np.linspace(0.0, 3.0, 31)
    zeros = np.zeros_like(x)
    errors = relative_pose_error(_trace(x, zeros, zeros, x, zeros, zeros + 0.1), 1.0)
    np.testing.assert_allclose(errors[:21], 2 * math.sin(0.05), rtol=1e-9)


def test_a_path_shorter_than_the_stretch_has_none_and_delta_must_be_positive():
    x = np.linspace(0.0, 0.5, 6)
    zeros = np.zeros_like(x)
    assert np.isnan(relative_pose_error(_trace(x, zeros, zeros, x, zeros, zeros), 1.0)).all()
    with pytest.raises(ValueError, match="delta_m"):
        relative_pose_error(_trace(x, zeros, zeros, x, zeros, zeros), 0.0)
