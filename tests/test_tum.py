"""TUM trajectory files (``sim.tum``): the line format by hand, and files from which the
RMS position error is the flight's own ``pose_error.ate_rmse_m``, as ``evo_ape tum``
(without alignment) computes it from them."""

import math

import numpy as np
import pytest

from sonarnav import Config, load_world, make_planner, run_episode
from sonarnav.sim.tum import save_trajectories, tum_lines


def test_a_tum_line_is_time_position_and_the_yaw_quaternion():
    (line,) = tum_lines([1.5], [2.0], [-3.25], [math.pi / 2])
    fields = [float(v) for v in line.split()]
    h = math.sqrt(0.5)                    # a quarter turn about z: (0, 0, sin 45°, cos 45°)
    assert fields == pytest.approx([1.5, 2.0, -3.25, 0.0, 0.0, 0.0, h, h], abs=1e-9)


def test_the_files_give_the_flights_pose_error(tmp_path):
    config = Config().with_overrides(["sim.time_limit_s=3", "localization.method=dead-reckoning",
                                      "odometry.preset=poor"])
    episode = run_episode(load_world("fig3-1"), make_planner("vfh-star", config), config,
                          np.random.default_rng(1))
    truth, estimate = save_trajectories(episode.trace, tmp_path / "flight")
    assert (truth.name, estimate.name) == ("flight_truth.tum", "flight_estimate.tum")
    a, b = (np.loadtxt(p, comments="#") for p in (truth, estimate))
    assert a.shape == b.shape == (len(episode.trace.t), 8)
    assert np.array_equal(a[:, 0], b[:, 0])
    assert np.allclose(np.hypot(a[:, 6], a[:, 7]), 1.0, atol=1e-8)      # unit quaternions
    error = np.hypot(*(a[:, 1:3] - b[:, 1:3]).T)
    assert math.sqrt(np.mean(error ** 2)) == pytest.approx(episode.pose_error.ate_rmse_m,
                                                           abs=2e-6)   # 1 µm printed
    assert episode.pose_error.ate_rmse_m > 0.001
