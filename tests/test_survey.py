import math

import numpy as np
import pytest

from helpers import observe
from sonarnav.config import Config
from sonarnav.evaluation.survey import RouteFollower, survey
from sonarnav.geometry import Pose
from sonarnav.world import load_world


def test_route_follower_heads_at_the_current_waypoint_and_moves_on():
    follower = RouteFollower([(1.0, 0.0), (1.0, 5.0)], Config())
    follower.reset()
    first = follower.decide(observe(None, Pose(0.0, 0.0, 0.0), None))
    assert first.command.heading == pytest.approx(0.0)
    assert first.command.speed == pytest.approx(Config().vehicle.max_speed_mps)
    # within reach of waypoint 0: head for waypoint 1, due north, a 90° turn → hover
    second = follower.decide(observe(None, Pose(0.8, 0.0, 0.0), None))
    assert second.record == 1                  # the waypoint index
    assert second.command.heading == pytest.approx(math.atan2(5.0, 0.2))
    assert second.command.speed == pytest.approx(
        Config().vehicle.max_speed_mps * math.cos(math.atan2(5.0, 0.2)))
    with pytest.raises(ValueError, match="at least one waypoint"):
        RouteFollower([], Config())


def test_mapping_quality_on_the_fig3_1_route_with_spurious_returns():
    """Chapter 3's voting keeps the map clean despite 5 % spurious returns and 2 % misses.

    Measured (README): precision ≈ 0.92 and recall ≈ 0.80 over seeds 0–4; the floors
    below leave room for seed-to-seed spread, not for a broken vote or beam.
    """
    world = load_world("fig3-1")
    config = Config().with_overrides(["sonar.p_spurious=0.05"])
    results = [survey(world, config, np.random.default_rng(seed)) for seed in range(3)]
    assert all(episode.outcome == "reached" for episode, _ in results)
    precision = np.mean([q.precision for _, q in results])
    recall = np.mean([q.recall for _, q in results])
    assert precision >= 0.85
    assert recall >= 0.70


def test_survey_needs_a_route():
    with pytest.raises(ValueError, match="no survey route"):
        survey(load_world("room"), Config(), np.random.default_rng(0))
