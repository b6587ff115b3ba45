"""Recovery from a stall (``planning.recovery``, in ``vfh-star-global``): the stall clock,
the back-up along the flown trace, the turn, the marks of the tried place (against a
brute-force disc), the count in the episode's statistics and the report, and a BARN
world where a stalled vehicle gets through with it and stays trapped without."""

import math

import numpy as np
import pytest

from helpers import observe, open_grid
from sonarnav import Config, load_world, make_planner, run_episode
from sonarnav.evaluation.summary import markdown_report, summarize
from sonarnav.geometry import Pose
from sonarnav.planning.motion import LOOK_STEP
from sonarnav.planning.recovery import (
    BACKUP,
    STALL_SPEED,
    TRACE_STEP_M,
    TURN,
    Recovery,
    RecoveryConfig,
)
from sonarnav.planning.route import RouteConfig
from sonarnav.planning.route_incremental import IncrementalRoute

ROUTE = Config().group(RouteConfig)
VEHICLE = Config().vehicle


def _recovery(**changes) -> Recovery:
    return Recovery(RecoveryConfig(**changes), ROUTE, VEHICLE)


def test_the_stall_clock_runs_only_while_the_vehicle_holds_still():
    """Not moved stall_m and commanded < STALL_SPEED for stall_s: stalled; moving that
    far, a faster command or resting on purpose restarts the clock; stall_s = 0: never."""
    r = _recovery(stall_s=8.0, stall_m=0.3)
    r.observe(1.0, 1.0, 0.0, speed=0.0)
    r.observe(1.2, 1.0, 7.9, speed=0.0)               # 0.2 m: still in the same place
    assert not r.stalled(7.9) and r.stalled(8.0)
    r.observe(1.31, 1.0, 8.0, speed=0.0)              # 0.31 m from the anchor: moved
    assert not r.stalled(15.9) and r.stalled(16.0)
    r.observe(1.31, 1.0, 16.0, speed=STALL_SPEED)     # commanding motion: not stalled
    assert not r.stalled(23.9) and r.stalled(24.0)
    r.observe(1.31, 1.0, 24.0, speed=0.0, resting=True)
    assert not r.stalled(31.9)
    never = _recovery(stall_s=0.0)
    never.observe(0.0, 0.0, 0.0, speed=0.0)
    assert not never.stalled(1e6)


def test_the_trace_keeps_a_point_every_trace_step_and_backs_up_over_backup_m():
    r = _recovery(backup_m=1.0)
    for i in range(33):                                # 2 m east in 1/16 m steps
        r.observe(i / 16, 0.0, 0.1 * i, speed=1.0)
    xs = [x for x, _ in r.trace]
    assert TRACE_STEP_M == 0.1 and np.all(np.diff(xs) == 0.125)   # every other sample
    targets = [r.trace[i] for i in r._backup_targets()]   # newest first, not where it is
    assert targets == [(2.0 - 0.125 * k, 0.0) for k in range(1, 9)]   # 1 m of trace


class _Engine:
    def __init__(self):
        self.marks = []

    def mark_tried(self, grid, x, y, radius_m, visits):
        self.marks.append((x, y, radius_m, visits))


def test_a_stall_backs_up_turning_first_then_turns_in_place_then_marks_and_replans():
    r = _recovery(stall_s=2.0, backup_s=3.0, spin_s=1.0, tried_m=0.6, tried_visits=30.0)
    grid, engine = open_grid(), _Engine()
    from sonarnav.planning import make_planner
    table = make_planner("vfh-star-global", Config()).local.active_window(0.15)
    for i in range(9):                                 # flown 1 m east to (4, 5)
        r.observe(3.0 + i / 8, 5.0, 0.1 * i, speed=1.0)
    here = Pose(4.0, 5.0, 0.0)
    t = 1.0
    r.observe(4.0, 5.0, t, speed=0.0)
    assert r.command(observe(grid, here, (9.0, 5.0), t_s=t), engine, table) == (None, False)
    t = 3.0                                            # 2 s still: stalled
    r.observe(4.0, 5.0, t, speed=0.0)
    command, replan = r.command(observe(grid, here, (9.0, 5.0), t_s=t), engine, table)
    assert r.stage == BACKUP and r.count == 1 and not replan
    assert command.speed == 0.0 and abs(command.heading) == pytest.approx(math.pi)  # turn
    turned = Pose(4.0, 5.0, math.pi - math.radians(10))      # within 15°: it flies
    command, _ = r.command(observe(grid, turned, (9.0, 5.0), t_s=3.2), engine, table)
    assert 0.0 < command.speed <= ROUTE.narrow_speed_mps
    passed = Pose(3.875, 5.0, math.pi)           # at the first trace point behind it
    r.observe(3.9, 5.0, 3.4, speed=command.speed)        # backing up adds no trace point
    r.command(observe(grid, passed, (9.0, 5.0), t_s=3.4), engine, table)
    assert r.trace[-1] == (3.875, 5.0) and len(r.trace) == 8   # the stretch backed over goes
    command, _ = r.command(observe(grid, turned, (9.0, 5.0), t_s=6.0), engine, table)
    assert r.stage == TURN and command == type(command)(turned.yaw + LOOK_STEP, 0.0)
    command, replan = r.command(observe(grid, turned, (9.0, 5.0), t_s=7.0), engine, table)
    assert (command, replan, r.stage) == (None, True, "")
    assert engine.marks == [(4.0, 5.0, 0.6, 30.0)]            # where it stalled


def test_mark_tried_adds_visits_to_the_cells_of_the_disc_as_brute_force_finds_them():
    grid = open_grid(40, 0.075)
    engine = IncrementalRoute(ROUTE, VEHICLE.radius_m)
    engine.visit(grid, 0.5, 0.5)
    before = engine.visits.copy()
    engine.mark_tried(grid, 1.43, 1.51, 0.6, 30.0)
    g = grid.geometry
    iy, ix = np.mgrid[0:g.height, 0:g.width]
    cx, cy = g.origin_x + (ix + 0.5) * g.resolution, g.origin_y + (iy + 0.5) * g.resolution
    inside = np.hypot(cx - 1.43, cy - 1.51) <= 0.6
    np.testing.assert_array_equal(engine.visits, before + 30.0 * inside)


def _barn(world: str, seed: int, *overrides: str):
    config = Config().with_overrides(["sim.goal_tolerance_m=1", "sim.time_limit_s=100",
                                      *overrides])
    return run_episode(load_world(world), make_planner("vfh-star-global", config), config,
                       np.random.default_rng(seed), start=Pose(-2.25, 3.0, math.pi / 2),
                       goal=(-2.25, 13.0), record=True)


@pytest.mark.slow
def test_a_barn_world_where_the_stalled_vehicle_gets_through_only_with_recovery():
    """barn-138 with its benchmark seed: without recovery the narrow follower holds at
    0 m/s for 60 s (trapped); with it the vehicle backs off, turns, and reaches the
    goal. The recoveries are counted in the episode's statistics, once per stall."""
    seed = 621309687319460732
    without = _barn("barn-138", seed, "recovery.stall_s=0")
    assert without.outcome == "trapped" and without.stats.recoveries == 0
    episode = _barn("barn-138", seed)
    assert episode.outcome == "reached"
    begun = [d for d in episode.trace.decisions if d.decision.recovery]
    assert episode.stats.recoveries == len(begun) >= 1
    assert episode.trace.decisions[-1].decision.record.recoveries == len(begun)
    stages = {d.decision.record.recovery for d in episode.trace.decisions}
    assert {BACKUP, TURN} <= stages


def test_the_report_counts_recoveries_per_planner():
    rows = [{"planner": "vfh-star-global", "world": "w", "task_id": f"t{i}", "run": 0,
             "outcome": "reached", "path_length_m": 1.0, "shortest_path_m": 1.0,
             "recoveries": n} for i, n in enumerate([0, 2, 1])]
    summary = summarize(rows)
    stats = summary["planners"]["vfh-star-global"]
    assert (stats["recoveries"], stats["episodes_with_recoveries"]) == (3, 2)
    assert "3 in 2 episodes" in markdown_report(summary, rows)
