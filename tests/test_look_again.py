"""``vfh-star-look``: VFH* that yaws a full turn and probes before the thesis's 180° yaw."""

import math

import numpy as np

from helpers import XY, observe, open_grid
from sonarnav.config import Config
from sonarnav.geometry import Pose, angle_diff
from sonarnav.planning import make_planner
from sonarnav.planning.look_again import PROBE_M, LookRecord
from sonarnav.planning.records import HistogramRecord


def ringed_grid(radius_m: float = 1.3):
    """Declared free everywhere but a ring of confirmed cells ``radius_m`` around (XY, XY)."""
    grid = open_grid()
    g = grid.geometry
    iy, ix = np.mgrid[0:g.height, 0:g.width]
    x, y = g.cell_to_world(ix, iy)
    d = np.hypot(x - XY, y - XY)
    grid.counts[np.abs(d - radius_m) < g.resolution] = 20
    return grid


def test_vfh_star_turns_half_round_when_trapped():
    planner = make_planner("vfh-star", Config())
    decision = planner.decide(observe(ringed_grid(), Pose(XY, XY, 0.0), (XY + 5, XY)))
    assert decision.trapped
    assert abs(angle_diff(decision.command.heading, math.pi)) < 1e-9


def test_look_again_spins_then_probes_then_gives_up_as_the_thesis_does():
    planner = make_planner("vfh-star-look", Config())
    planner.reset(np.random.default_rng(0))
    grid, goal = ringed_grid(), (XY + 5, XY)
    pose = Pose(XY, XY, 0.0)
    first = planner.decide(observe(grid, pose, goal))
    assert first.trapped and first.direction is None
    assert isinstance(first.record, LookRecord) and first.record.phase == "spin"
    assert first.record.looks == ((XY, XY),)
    assert abs(angle_diff(first.command.heading, 2 * math.pi / 3)) < 1e-9
    assert first.command.speed == 0.0
    # turn as commanded: 120°, 240°, then back to 0°, where VFH* is trapped again
    headings = []
    decision = first
    for _ in range(3):
        pose = Pose(pose.x, pose.y, decision.command.heading)
        headings.append(pose.yaw)
        decision = planner.decide(observe(grid, pose, goal))
    assert [round(math.degrees(h)) % 360 for h in headings] == [120, 240, 0]
    # near the place it looked from: a probing move, towards the goal (the ring is round)
    assert decision.trapped and decision.record.phase == "probe"
    assert abs(angle_diff(decision.command.heading, 0.0)) < 1e-9
    assert decision.command.speed > 0
    # having flown the probe (and stopped) it looks again from the new place
    pose = Pose(XY + PROBE_M + 0.01, XY, 0.0)
    decision = planner.decide(observe(grid, pose, goal))
    assert decision.record.phase == "spin" and decision.command.speed == 0.0
    assert decision.record.looks == ((XY, XY), (pose.x, pose.y))
    # reset forgets the places looked from
    planner.reset(np.random.default_rng(0))
    again = planner.decide(observe(grid, Pose(XY, XY, 0.0), goal))
    assert again.record.looks == ((XY, XY),)


def test_look_again_falls_back_to_the_thesis_turn_with_no_room_to_probe():
    planner = make_planner("vfh-star-look", Config())
    grid, goal = ringed_grid(0.8), (XY + 5, XY)
    pose = Pose(XY, XY, 0.0)
    decision = planner.decide(observe(grid, pose, goal))
    for _ in range(3):                      # the full turn
        pose = Pose(pose.x, pose.y, decision.command.heading)
        decision = planner.decide(observe(grid, pose, goal))
    assert decision.trapped and isinstance(decision.record, HistogramRecord)
    assert abs(angle_diff(decision.command.heading, math.pi)) < 1e-9
