"""Where the on-board stack's pose comes from (``localization.method``): the known pose of
the thesis (``truth``), dead reckoning on the odometry, the nearest-neighbour map
correction of the thesis's chapter 6, and a particle filter on the vehicle's own map.

Importing this package registers every estimator (``base.estimator``)."""

from sonarnav.localization import dead_reckoning, nn_correction, particle_filter
from sonarnav.localization.base import KnownPose, PoseEstimator, estimator, make_estimator

__all__ = ["KnownPose", "PoseEstimator", "dead_reckoning", "estimator", "make_estimator",
           "nn_correction", "particle_filter"]
