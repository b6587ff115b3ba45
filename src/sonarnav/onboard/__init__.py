"""What runs on the vehicle: the sensor monitor, the pose estimator, the certainty grid,
the planner and the speed limits, behind one small interface (``Autopilot``) that the
simulator drives with sensor data, and that a runtime on a companion computer can drive
the same way."""

from sonarnav.onboard.autopilot import Autopilot, Decided
from sonarnav.onboard.monitor import Detection, SensorMonitor

__all__ = ["Autopilot", "Decided", "Detection", "SensorMonitor"]
