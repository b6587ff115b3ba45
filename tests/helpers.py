"""Small builders shared by the planner tests."""

from sonarnav.planning import Observation
from sonarnav.types import VehicleState


def observe(grid, pose, goal, *, speed: float = 0.0, t_s: float = 0.0,
            period_s: float = 0.2, goal_tolerance_m: float = 0.3) -> Observation:
    """The observation of a vehicle at ``pose`` flying at ``speed`` (m/s) towards ``goal``."""
    return Observation(grid, VehicleState(pose.x, pose.y, pose.yaw, speed), goal, t_s,
                       period_s, goal_tolerance_m)
