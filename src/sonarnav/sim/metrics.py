"""Behaviour measures computed from a recorded ``Trace`` (after the flight)."""

from __future__ import annotations

import math

import numpy as np

from sonarnav.geometry import angle_diff


def heading_reversals(trace, *, min_deg: float = 10.0) -> int:
    """How often the commanded heading switches sides of the goal direction (chatter).

    For every decision, the side is the sign of the angle (rad) from the bearing to the
    goal to the commanded heading, when that angle exceeds ``min_deg`` degrees (smaller
    deviations count as heading at the goal and keep the previous side). A reversal is a
    change of side between successive decisions: passing an obstacle on the left, then
    on the right, then on the left again counts 2. Thesis §5.1, figure 5.5.
    """
    threshold = math.radians(min_deg)
    sides = []
    for record in trace.decisions:
        command = record.decision.command
        deviation = angle_diff(command.heading, record.pose.bearing_to(trace.goal))
        if abs(deviation) > threshold and command.speed > 0:
            sides.append(np.sign(deviation))
    return int(np.count_nonzero(np.diff(sides))) if len(sides) > 1 else 0
