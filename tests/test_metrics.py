import math
from types import SimpleNamespace

from sonarnav.geometry import Pose
from sonarnav.planning import Decision
from sonarnav.recording import DecisionRecord
from sonarnav.sim.metrics import heading_reversals
from sonarnav.types import Command


def trace_of(headings_deg, speed=1.0):
    """A trace whose decisions sit at the origin with the goal due north."""
    decisions = [DecisionRecord(0.2 * i, Pose(0.0, 0.0, math.pi / 2),
                                Decision(Command(math.radians(h), speed)), 0.0)
                 for i, h in enumerate(headings_deg)]
    return SimpleNamespace(goal=(0.0, 10.0), decisions=decisions)


def test_left_right_left_is_two_reversals():
    # 90° is the goal direction: 120° is left of it, 60° right
    assert heading_reversals(trace_of([120, 60, 120])) == 2


def test_small_deviations_and_hovering_keep_the_side():
    assert heading_reversals(trace_of([120, 95, 85, 130, 60])) == 1   # ±5° ignored
    assert heading_reversals(trace_of([120, 60, 120], speed=0.0)) == 0
    assert heading_reversals(trace_of([])) == 0
