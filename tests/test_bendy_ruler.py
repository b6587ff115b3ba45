"""BendyRuler (planning.bendy_ruler): closed-form scenarios on hand-made certainty grids,
the probe margins against a brute-force oracle, and the planner contract."""

import math

import numpy as np
import pytest

from helpers import CENTRE, RES, XY, goal_at, observe, open_grid
from sonarnav.config import Config, ConfigError
from sonarnav.geometry import Pose, angle_diff
from sonarnav.planning import check_planner, make_planner
from sonarnav.planning.bendy_ruler import (
    STEP2_OFFSETS,
    BendyRulerConfig,
    BendyRulerRecord,
    occupied_points,
    probe_bearings,
    probe_margin,
    step1_margins,
    step2_margins,
)
from sonarnav.planning.motion import stopping_speed

CONFIG = Config()
R_BODY = CONFIG.vehicle.radius_m
MARGIN_MAX = CONFIG.planner.r_buffer_m


def planner():
    return make_planner("bendy-ruler", CONFIG)


def wall(grid, column: int, low: int, high: int) -> None:
    """Occupied cells in ``column`` cells ahead (+x) of the vehicle's cell, rows ``low`` …
    ``high`` relative to it."""
    grid.counts[CENTRE + low:CENTRE + high + 1, CENTRE + column] = CONFIG.grid.c_max


def bearing_deg(decision) -> float:
    return math.degrees(decision.direction)


def test_probe_bearings_alternate_left_then_right_out_to_170_degrees():
    b = np.degrees(probe_bearings(0.0))
    assert b.size == 69
    np.testing.assert_allclose(b[:5], [0, 5, -5, 10, -10], atol=1e-9)
    assert np.max(np.abs(b)) == pytest.approx(170.0)
    wrapped = np.degrees(probe_bearings(math.radians(175.0)))
    assert wrapped[1] == pytest.approx(-180.0) or wrapped[1] == pytest.approx(180.0)
    assert np.all((wrapped > -180.0 - 1e-9) & (wrapped <= 180.0 + 1e-9))


def test_open_space_heads_straight_at_the_goal_at_full_speed():
    pose = Pose(XY, XY, math.radians(30.0))
    decision = planner().decide(observe(open_grid(), pose, goal_at(30.0)))
    record = decision.record
    assert isinstance(record, BendyRulerRecord)
    assert record.mode == "direct"
    assert decision.direction == pytest.approx(math.radians(30.0))
    assert decision.command.heading == pytest.approx(math.radians(30.0))
    assert decision.command.speed == pytest.approx(CONFIG.vehicle.max_speed_mps)
    assert not decision.trapped and np.all(np.isinf(record.margins))


def test_wall_across_the_goal_direction_goes_round_its_nearer_end():
    grid = open_grid()
    wall(grid, 8, -8, 14)          # 1.2 m ahead; ends 1.2 m to the right, 2.1 m to the left
    decision = planner().decide(observe(grid, Pose(XY, XY, 0.0), goal_at(0.0)))
    record = decision.record
    assert record.mode == "two-step"
    assert bearing_deg(decision) == pytest.approx(-60.0)
    chosen = int(np.argmin(np.abs(record.bearings - decision.direction)))
    mirror = int(np.argmin(np.abs(record.bearings + decision.direction)))
    assert record.margins[chosen] > MARGIN_MAX > record.margins[mirror]
    # every bearing nearer the goal direction fails the margin
    assert np.all(record.margins[:chosen] <= MARGIN_MAX)


def test_a_bearing_change_is_resisted_while_the_previous_one_stays_clear():
    first, second = open_grid(), open_grid()
    wall(first, 8, -8, 14)         # right end nearer: −60°
    wall(second, 8, -8, 7)         # now the left end is as near, and probed first: +60°
    pose, goal = Pose(XY, XY, 0.0), goal_at(0.0)
    fresh = planner().decide(observe(second, pose, goal))
    assert bearing_deg(fresh) == pytest.approx(60.0)
    bendy = planner()
    assert bearing_deg(bendy.decide(observe(first, pose, goal))) == pytest.approx(-60.0)
    kept = bendy.decide(observe(second, pose, goal))
    assert bearing_deg(kept) == pytest.approx(-60.0)
    assert kept.record.resisted
    assert kept.record.previous_margin > MARGIN_MAX
    new_margin = fresh.record.margins[np.argmin(np.abs(fresh.record.bearings
                                                       - fresh.direction))]
    assert new_margin < CONFIG.group(BendyRulerConfig).cont_ratio * kept.record.previous_margin


def test_the_previous_bearing_is_dropped_once_it_is_blocked():
    first, second = open_grid(), open_grid()
    wall(first, 8, -8, 14)
    wall(second, 8, -14, 12)       # the right end moves out of reach: left wins
    pose, goal = Pose(XY, XY, 0.0), goal_at(0.0)
    bendy = planner()
    bendy.decide(observe(first, pose, goal))
    changed = bendy.decide(observe(second, pose, goal))
    assert bearing_deg(changed) == pytest.approx(70.0)
    assert not changed.record.resisted and changed.record.previous_margin < MARGIN_MAX


def test_without_resistance_the_bearing_flips():
    config = CONFIG.with_overrides(["planner.bendy_cont_ratio=0"])
    first, second = open_grid(), open_grid()
    wall(first, 8, -8, 14)
    wall(second, 8, -8, 7)
    pose, goal = Pose(XY, XY, 0.0), goal_at(0.0)
    bendy = make_planner("bendy-ruler", config)
    bendy.decide(observe(first, pose, goal))
    assert bearing_deg(bendy.decide(observe(second, pose, goal))) == pytest.approx(60.0)


def _fly(grid, pose: Pose, goal, decisions: int, period_s: float = 0.2):
    """Closed loop on a fixed grid: each command flown for one period along the commanded
    heading at the commanded speed (the vehicle's turn dynamics left out)."""
    bendy, poses = planner(), [pose]
    for _ in range(decisions):
        decision = bendy.decide(observe(grid, pose, goal, speed=0.0, period_s=period_s))
        step = decision.command.speed * period_s
        h = decision.command.heading
        pose = Pose(pose.x + step * math.cos(h), pose.y + step * math.sin(h), h)
        poses.append(pose)
    return poses


def test_a_corridor_is_flown_clear_of_both_walls():
    grid = open_grid()
    half = 6                                      # walls 6 cells either side: 1.8 m apart
    grid.counts[CENTRE - half, CENTRE - 20:CENTRE + 30] = CONFIG.grid.c_max
    grid.counts[CENTRE + half, CENTRE - 20:CENTRE + 30] = CONFIG.grid.c_max
    start = Pose(XY, XY + 0.3, 0.0)               # 0.3 m off the centre line
    goal = (XY + 9.0, XY + 2.0)                   # beyond the far end, off to the left
    poses = _fly(grid, start, goal, 40)
    inside = [p for p in poses if p.x < (CENTRE + 30) * RES]
    assert poses[-1].x > (CENTRE + 30) * RES      # through the corridor
    wall_y = np.array([CENTRE - half + 0.5, CENTRE + half + 0.5]) * RES
    offsets = np.array([p.y for p in inside])
    clearance = np.min(np.abs(offsets[:, None] - wall_y[None, :]))
    assert clearance > R_BODY + MARGIN_MAX - 0.02          # never nearer than r_obs
    assert np.mean(np.abs(offsets - XY)) < 0.3             # mostly near the centre line
    assert np.all(offsets > XY - 0.1)                      # never over to the far wall


def test_boxed_in_it_reports_trapped_and_stops():
    grid = open_grid()
    iy, ix = np.mgrid[0:80, 0:80]
    r = np.hypot(ix - CENTRE, iy - CENTRE) * RES
    grid.counts[(r >= 0.45) & (r <= 0.6)] = CONFIG.grid.c_max
    pose = Pose(XY, XY, 0.5)
    moving = planner().decide(observe(grid, pose, goal_at(90.0), speed=1.0))
    assert moving.trapped and moving.direction is None
    assert moving.record.mode == "trapped" and moving.record.chosen is None
    assert moving.command.speed == 0.0 and moving.command.heading == pytest.approx(0.5)
    assert np.all(moving.record.margins <= 0.0)
    hovering = planner().decide(observe(grid, pose, goal_at(90.0), speed=0.0))
    best = moving.record.bearings[np.argmax(moving.record.margins)]
    assert hovering.trapped and hovering.command.heading == pytest.approx(best)


def test_the_lookahead_shrinks_when_nothing_clears_and_grows_back_in_the_open():
    narrow = open_grid()                          # walls 0.3 m either side of the centre
    narrow.counts[CENTRE - 2, :] = narrow.counts[CENTRE + 2, :] = CONFIG.grid.c_max
    pose, goal = Pose(XY, XY, 0.0), goal_at(0.0)
    bendy, lookahead = planner(), CONFIG.group(BendyRulerConfig).lookahead_m
    inside = [bendy.decide(observe(narrow, pose, goal)) for _ in range(2)]
    for decision in inside:                       # 0.3 − r_body = 0.03 m: below the margin
        assert decision.record.mode == "best-margin" and not decision.trapped
        assert decision.direction == pytest.approx(0.0)
        assert np.max(decision.record.margins) == pytest.approx(0.3 - R_BODY)
    out = [bendy.decide(observe(open_grid(), pose, goal)) for _ in range(3)]
    assert [d.record.mode for d in out] == ["direct"] * 3
    np.testing.assert_allclose([d.record.lookahead_m for d in inside + out],
                               np.array([1.0, 0.9, 0.81, 0.891, 0.9801]) * lookahead)


def test_with_no_positive_margin_step_one_is_probed_again_at_half_the_lookahead():
    room = open_grid()
    iy, ix = np.mgrid[0:80, 0:80]
    r = np.hypot(ix - CENTRE, iy - CENTRE) * RES
    room.counts[(r >= 1.8) & (r <= 2.0)] = CONFIG.grid.c_max   # a room 3.6 m across
    decision = planner().decide(observe(room, Pose(XY, XY, 0.0), goal_at(0.0)))
    lookahead = CONFIG.group(BendyRulerConfig).lookahead_m
    assert lookahead + R_BODY > 1.8                     # every probe of L would touch
    assert decision.record.lookahead_m == pytest.approx(0.5 * lookahead)
    assert not decision.trapped and np.max(decision.record.margins) > MARGIN_MAX


def _segment_point_oracle(a, b, p) -> float:
    """Distance (m) from point ``p`` to segment ``a``–``b`` by dense sampling of the
    segment (one sample per 0.1 mm) — no projection formula."""
    n = max(2, int(math.dist(a, b) / 1e-4) + 1)
    t = np.linspace(0.0, 1.0, n)
    xs, ys = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
    return float(np.min(np.hypot(xs - p[0], ys - p[1])))


def test_probe_margins_match_a_brute_force_oracle():
    rng = np.random.default_rng(3)
    grid = open_grid()
    grid.counts[rng.random(grid.counts.shape) < 0.03] = CONFIG.grid.c_max
    grid.counts[CENTRE, CENTRE] = CONFIG.grid.c_max          # the vehicle's own cell
    pose = Pose(XY + 0.04, XY - 0.05, 0.0)
    points = occupied_points(grid.counts, grid._grid_params, grid.threshold, pose.x,
                             pose.y, 3.0)
    # oracle of the points: every occupied cell centre in the square but the own cell
    g = grid.geometry
    rows, cols = np.nonzero(grid.occupied)
    cx, cy = g.origin_x + (cols + 0.5) * RES, g.origin_y + (rows + 0.5) * RES
    own = (cols == CENTRE) & (rows == CENTRE)
    near = (np.abs(cols - CENTRE) <= math.ceil(3.0 / RES)) & \
        (np.abs(rows - CENTRE) <= math.ceil(3.0 / RES)) & ~own
    assert sorted(zip(*points, strict=True)) == sorted(zip(cx[near], cy[near], strict=True))
    bearings = rng.uniform(-math.pi, math.pi, 12)
    lengths = np.concatenate(([0.0], rng.uniform(0.1, 2.5, 11)))
    for bearing, length in zip(bearings, lengths, strict=True):
        end = (pose.x + length * math.cos(bearing), pose.y + length * math.sin(bearing))
        oracle = min(_segment_point_oracle(pose.xy, end, p)
                     for p in zip(*points, strict=True)) - R_BODY
        margin = probe_margin(pose.x, pose.y, bearing, length, *points, R_BODY)
        assert margin == pytest.approx(oracle, abs=1e-4)
    np.testing.assert_array_equal(
        step1_margins(pose.x, pose.y, bearings, 1.5, *points, R_BODY),
        [probe_margin(pose.x, pose.y, b, 1.5, *points, R_BODY) for b in bearings])


def test_step_two_probes_from_the_end_of_each_clear_step_one_probe_towards_the_goal():
    rng = np.random.default_rng(5)
    grid = open_grid()
    grid.counts[rng.random(grid.counts.shape) < 0.005] = CONFIG.grid.c_max
    x, y, goal = XY, XY, goal_at(20.0, 3.0)
    points = occupied_points(grid.counts, grid._grid_params, grid.threshold, x, y, 6.0)
    bearings = probe_bearings(math.radians(20.0))
    margins = step1_margins(x, y, bearings, 2.0, *points, R_BODY)
    rows, b2, m2, lengths = step2_margins(x, y, *goal, bearings, margins, 2.0, 2.4,
                                          MARGIN_MAX, STEP2_OFFSETS, *points, R_BODY)
    np.testing.assert_array_equal(rows, np.flatnonzero(margins > MARGIN_MAX))
    assert 0 < rows.size < bearings.size
    assert np.any(lengths < 2.4) and np.any(lengths == 2.4)   # ends near and far from the goal
    for r, k in enumerate(rows):
        ex, ey = x + 2.0 * math.cos(bearings[k]), y + 2.0 * math.sin(bearings[k])
        assert lengths[r] == pytest.approx(min(2.4, math.hypot(goal[0] - ex, goal[1] - ey)))
        to_goal = math.atan2(goal[1] - ey, goal[0] - ex)
        np.testing.assert_allclose(angle_diff(b2[r], to_goal), STEP2_OFFSETS, atol=1e-12)
        for m in range(3):
            end = (ex + lengths[r] * math.cos(b2[r, m]), ey + lengths[r] * math.sin(b2[r, m]))
            oracle = min(_segment_point_oracle((ex, ey), end, p)
                         for p in zip(*points, strict=True)) - R_BODY
            assert m2[r, m] == pytest.approx(oracle, abs=1e-4)


def test_no_occupied_cells_give_infinite_margins():
    empty = np.empty(0)
    assert math.isinf(probe_margin(0.0, 0.0, 1.0, 2.0, empty, empty, R_BODY))


def test_bendy_parameters_are_validated():
    with pytest.raises(ConfigError, match="bendy_lookahead_m"):
        CONFIG.with_overrides(["planner.bendy_lookahead_m=0"])
    with pytest.raises(ConfigError, match="bendy_cont_angle_deg"):
        CONFIG.with_overrides(["planner.bendy_cont_angle_deg=200"])


def test_bendy_ruler_keeps_the_planner_contract():
    check_planner("bendy-ruler")


def test_goal_bearing_wraps():
    """A goal straight behind (bearing ±180°) is probed first and flown directly."""
    pose = Pose(XY, XY, math.pi)
    decision = planner().decide(observe(open_grid(), pose, goal_at(180.0)))
    assert decision.record.mode == "direct"
    assert abs(angle_diff(decision.direction, math.pi)) < 1e-9


def test_the_speed_stops_short_of_a_post_on_the_nose_while_turning_away():
    grid = open_grid()
    wall(grid, 4, 0, 0)                           # one cell 0.6 m ahead of the nose
    decision = planner().decide(observe(grid, Pose(XY, XY, 0.0), goal_at(55.0)))
    assert decision.record.mode == "direct"       # 0.6·sin 55° − r_body > r_buffer
    nominal = CONFIG.vehicle.max_speed_mps * math.cos(decision.direction)
    # along the nose the centre comes within r_body + half a cell diagonal of the cell
    # after 0.6 − 0.27 − 0.106 m; the commanded heading itself is clear
    free = 0.6 - R_BODY - RES / math.sqrt(2.0)
    limit = stopping_speed(free, CONFIG.vehicle.max_accel_mps2, 0.2)
    assert limit < nominal
    assert decision.command.speed == pytest.approx(limit)


def test_a_decision_is_drawn_by_the_inspection_figure(tmp_path):
    from types import SimpleNamespace

    import matplotlib.pyplot as plt

    from sonarnav.plotting import inspect
    from sonarnav.plotting.inspect_bendy import draw_margins, draw_probes
    from sonarnav.recording import DecisionRecord
    from sonarnav.sim.recorders import Snapshot

    grid = open_grid()
    wall(grid, 8, -8, 14)
    decision = planner().decide(observe(grid, Pose(XY, XY, 0.0), goal_at(0.0)))
    fig, (a, b) = plt.subplots(1, 2)
    probes = draw_probes(a, decision)
    # 69 step-1 probes, 3 step-2 probes of the bearing flown, that bearing, vehicle, goal
    assert len(probes) == 69 + 3 + 1 + 2
    assert len(draw_margins(b, decision)) == 3
    plt.close(fig)
    t = np.array([0.0])
    trace = SimpleNamespace(decisions=[DecisionRecord(0.0, decision.record.pose, decision,
                                                      1e-4)],
                            snapshots=[Snapshot(0.0, grid.counts.copy())], t=t,
                            x=t + XY, y=t + XY, est_x=t + XY + 0.2, est_y=t + XY)
    out = inspect.inspect_episode(SimpleNamespace(trace=trace, grid=grid), 0,
                                  tmp_path / "bendy.png", planner_name="bendy-ruler", dpi=30)
    assert out.read_bytes()[:4] == b"\x89PNG"
