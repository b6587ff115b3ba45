"""VFH and VFH+ planners on synthetic certainty grids, hand-computed choices."""

import math
import re

import numpy as np
import pytest

from helpers import CENTRE, XY, goal_at, observe
from helpers import open_grid as make_grid
from sonarnav.config import Config, ConfigError, PlannerConfig
from sonarnav.geometry import Pose
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.planning import (
    VFHPlanner,
    VFHPlusPlanner,
    VFHStarPlanner,
    make_planner,
    planner_names,
)
from sonarnav.planning.clearance import free_distance
from sonarnav.planning.motion import goal_reach_speed, stopping_speed
from sonarnav.planning.vfh_plus import initial_cost
from sonarnav.planning.vfh_star import projected_cost
from sonarnav.types import Command


def test_registry_names_and_aliases():
    cfg = Config()
    assert set(planner_names()) == {"bendy-ruler", "vff", "vfh", "vfh-plus", "vfh-star",
        "vfh-star-global", "vfh-star-look", "rrt", "rrt-connect", "rrt-star",
        "informed-rrt-star", "dubins-rrt-star"}
    assert isinstance(make_planner("vfh", cfg), VFHPlanner)
    assert type(make_planner("vfh+", cfg)) is VFHPlusPlanner
    assert type(make_planner("VFH*", cfg)) is VFHStarPlanner
    assert make_planner("vfh-star", cfg).name == "vfh-star"
    with pytest.raises(ValueError, match=r"unknown planner 'vfh\+\+'"):
        make_planner("vfh++", cfg)


@pytest.mark.parametrize(("name", "suggestion"), [
    ("vfh-str", "vfh-star"), ("vhf-plus", "vfh-plus"), ("bendy_rular", "bendyruler"),
    ("vfh*-globl", "vfh*-global")])
def test_an_unknown_planner_name_gets_a_did_you_mean(name, suggestion):
    with pytest.raises(ValueError, match=re.escape(f"unknown planner {name!r}; did you mean "
                                                   f"{suggestion!r}? (accepted: ")):
        make_planner(name, Config())
    with pytest.raises(ValueError) as nothing_close:
        make_planner("zzzzzz", Config())
    assert "did you mean" not in str(nothing_close.value)


@pytest.mark.parametrize(("values", "message"), [
    ({"mu1": 4.0}, "mu1 > mu2 \\+ mu3"),
    ({"mu1": 4.0, "mu2": 2.0, "mu3": 2.0}, "goal-oriented"),
    ({"mu1_proj": 3.0, "mu2_proj": 1.0, "mu3_proj": 2.5}, "mu1_proj > mu2_proj"),
    ({"tau_low": 10.0, "tau_high": 5.0}, "tau_low <= tau_high"),
    ({"discount": 0.0}, "discount"),
    ({"discount": 1.01}, "discount"),
    ({"n_g": 0}, "n_g"),
    ({"window_cells": 32}, "odd"),
    ({"n_sectors": 7}, "divide 360"),
    ({"max_expansions": -1}, "max_expansions"),
])
def test_planner_config_validation(values, message):
    with pytest.raises(ConfigError, match=message):
        PlannerConfig(**values)


def test_equal_thresholds_and_unit_discount_are_accepted_and_take_effect():
    # the boundaries of the validation (τ_low = τ_high, λ = 1, n_g = 1) are accepted, and
    # the planners use them: a 2.5 m wall 1.5 m ahead, goal beyond it
    cfg = Config.from_dict({"planner": {"tau_low": 7000.0, "tau_high": 7000.0,
                                        "discount": 1.0, "n_g": 1}})
    grid = make_grid()
    grid.counts[CENTRE - 8:CENTRE + 9, CENTRE + 10] = 20
    d = VFHStarPlanner(cfg).decide(observe(grid, Pose(XY, XY, 0.0), goal_at(0.0)))
    assert d.record.histograms.thresholds == (7000.0, 7000.0)
    # n_g = 1: every branch is one step long, so the search picks the least g0 (4.20)
    tree, path = d.record.search.tree, d.record.search.path
    assert len(path) == 2 and all(n.depth <= 1 for n in tree)
    assert d.record.chosen_sector == min(d.record.candidates, key=lambda item: item[1])[0]
    # λ = 1: a projected step costs the same at every depth (4.22)
    assert projected_cost(10.0, 4.0, 13.0, 0.7, 9.0, 4, cfg.planner) == pytest.approx(
        projected_cost(10.0, 4.0, 13.0, 0.7, 9.0, 1, cfg.planner))


def test_vfh_chooses_the_candidate_least_deviating_from_the_target():
    # one c = 20 cell 8 cells east: m = 400·(257 − 64) = 77,200 in sector 0; after the
    # smoothing (l = 5) sectors −4 … 4 exceed 4,500 (the smallest, weight 1/11: 7,018),
    # sector ±5 gets nothing → one wide opening 5 … 67, candidates 13.5 and 58.5
    grid = make_grid()
    grid.counts[CENTRE, CENTRE + 8] = 20
    planner = VFHPlanner(Config.from_dict({"planner": {"vfh_threshold": 4500}}))
    d = planner.decide(observe(grid, Pose(XY, XY, 0.0), goal_at(5.0)))     # k_t = 1
    blocked = np.flatnonzero(d.record.histograms.binary)
    assert sorted(blocked % 72) == [0, 1, 2, 3, 4, 68, 69, 70, 71]
    assert d.record.histograms.primary[0] == pytest.approx(5 / 11 * 77200)
    assert sorted(c for c, _ in d.record.candidates) == [13.5, 58.5]
    assert d.record.chosen_sector == 13.5                     # Δ 12.5 < 14.5
    assert d.command.heading == pytest.approx(math.radians(67.5))
    assert d.command.speed == pytest.approx(1.524 * math.cos(math.radians(67.5)))
    assert not d.trapped and not d.searched


def test_vfh_plus_cost_by_hand_and_choice():
    # the same cell: d = 1.2 m, γ = arcsin(0.42/1.2) = 20.5° → sectors −4 … 4 blocked
    grid = make_grid()
    grid.counts[CENTRE, CENTRE + 8] = 20
    planner = VFHPlusPlanner(Config())
    d = planner.decide(observe(grid, Pose(XY, XY, 0.0), goal_at(5.0)))
    assert sorted(np.flatnonzero(d.record.histograms.masked) % 72) == [0, 1, 2, 3, 4, 68, 69, 70,
                                                                 71]
    costs = dict(d.record.candidates)
    # g0 = 5·Δ(c, 1) + 2·Δ(c, 0) + 2·Δ(c, 0): yaw 0 and no previous direction (= yaw)
    assert costs[13.5] == pytest.approx(5 * 12.5 + 2 * 13.5 + 2 * 13.5)     # 116.5
    assert costs[58.5] == pytest.approx(5 * 14.5 + 2 * 13.5 + 2 * 13.5)     # 126.5
    assert d.record.chosen_sector == 13.5


def test_initial_cost_by_hand():
    p = PlannerConfig()                            # μ = 5, 2, 2
    # c = 10, k_t = 4, θ = 40° (sector 8), k_{d,n−1} = 70 (12 sectors across 0)
    cost = initial_cost(10.0, 4.0, math.radians(40.0), 70.0, p)
    assert cost == pytest.approx(5 * 6 + 2 * 2 + 2 * 12)                    # 58


def test_vfh_plus_hysteresis_over_decisions_and_reset():
    # τ = 5,000 / 10,000; one c = 10 cell east: 12 cells → 100·(257 − 144) = 11,300 >
    # τ_high (blocked);
    # 13 cells → 8,800, between the thresholds (keeps its state); 15 cells → 3,200 < τ_low
    grid = make_grid()
    planner = VFHPlusPlanner(Config.from_dict({"planner": {"tau_low": 5000,
                                                           "tau_high": 10000}}))
    pose, goal = Pose(XY, XY, 0.0), goal_at(0.0)

    def blocked_at(distance_cells):
        grid.counts[CENTRE, CENTRE + 1:] = 0
        grid.counts[CENTRE, CENTRE + distance_cells] = 10
        return bool(planner.decide(observe(grid, pose, goal)).record.histograms.binary[0])

    assert [blocked_at(13), blocked_at(12), blocked_at(13), blocked_at(15),
            blocked_at(13)] == [False, True, True, False, False]
    blocked_at(12)
    planner.reset()
    assert not blocked_at(13)


@pytest.mark.parametrize("side", [1, -1])
def test_vfh_plus_masks_behind_an_obstacle_in_the_turning_circle(side):
    # flying east at 1.5 m/s: r_t = 1.5 / (π/3) = 1.43 m. A c = 20 cell 7 cells (1.05 m)
    # to one side is 0.38 m from that side's centre (< r_t + r_obs)
    grid = make_grid()
    grid.counts[CENTRE + 7 * side, CENTRE] = 20
    planner = VFHPlusPlanner(Config())
    goal = goal_at(0.0)
    d = planner.decide(observe(grid, Pose(XY, XY, 0.0), goal, speed=1.5))
    assert d.record.speed == pytest.approx(1.5)
    assert d.record.histograms.turn_radius == pytest.approx(1.5 / (math.pi / 3))
    left, right = d.record.histograms.limits
    masked, binary = d.record.histograms.masked, d.record.histograms.binary
    behind_this_side = 30 if side > 0 else 42          # 150° / 210°: free in H^b
    behind_other_side = 42 if side > 0 else 30
    assert not binary[behind_this_side] and masked[behind_this_side]
    assert not masked[behind_other_side]
    assert (left if side > 0 else right) == pytest.approx(math.pi / 2)
    assert (right if side > 0 else left) == pytest.approx(math.pi)


def boxed_in(grid: CertaintyGrid) -> None:
    """A ring of c = 20 cells 3 cells around the vehicle: every sector blocked."""
    for ix in range(CENTRE - 3, CENTRE + 4):
        for iy in range(CENTRE - 3, CENTRE + 4):
            if max(abs(ix - CENTRE), abs(iy - CENTRE)) == 3:
                grid.counts[iy, ix] = 20


@pytest.mark.parametrize("name", ["vfh", "vfh-plus", "vfh-star"])
def test_all_sectors_blocked_gives_stop_and_turn(name):
    grid = make_grid()
    boxed_in(grid)
    planner = make_planner(name, Config())
    yaw = 0.3
    d = planner.decide(observe(grid, Pose(XY, XY, yaw), goal_at(0.0)))
    assert d.trapped
    assert d.record.histograms.masked.all() and d.record.candidates == []
    assert d.command.speed == 0.0
    assert d.command.heading == pytest.approx(yaw + math.pi - 2 * math.pi)
    assert math.isfinite(d.command.heading)
    # the manoeuvre is held (not restarted) while the vehicle turns ...
    d2 = planner.decide(observe(grid, Pose(XY, XY, yaw + 1.0), goal_at(0.0)))
    assert not d2.trapped and d2.record.escaping
    assert d2.command == d.command
    # ... and ends once the vehicle points the new way; then it carries on
    d3 = planner.decide(observe(grid, Pose(XY, XY, d.command.heading), goal_at(0.0)))
    assert d3.trapped and d3.command.heading == pytest.approx(yaw)


@pytest.mark.parametrize("name", ["vfh", "vfh-plus", "vfh-star"])
def test_inside_an_obstacle_never_nan(name):
    grid = make_grid()
    grid.counts[:] = 20
    d = make_planner(name, Config()).decide(observe(grid, Pose(XY, XY, -2.0), goal_at(90.0)))
    assert d.trapped and d.command.speed == 0.0 and math.isfinite(d.command.heading)
    assert np.all(np.isfinite(d.record.histograms.primary))


def test_empty_grid_heads_straight_at_the_goal():
    grid = make_grid()
    for name in ("vfh", "vfh-plus", "vfh-star"):
        d = make_planner(name, Config()).decide(observe(grid, Pose(XY, XY, 0.5), goal_at(40.0)))
        assert d.command.heading == pytest.approx(math.radians(40.0))
        assert d.command.speed == pytest.approx(1.524 * math.cos(math.radians(40) - 0.5))
        assert not d.trapped and not d.searched


def test_stopping_speed_by_hand():
    # v·T + v²/(2a) = D with D = 1 m, a = 1 m/s², T = 0.2 s: v = √(0.04 + 2) − 0.2
    assert stopping_speed(1.0, 1.0, 0.2) == pytest.approx(math.sqrt(2.04) - 0.2)
    assert stopping_speed(-0.1, 1.0, 0.2) == 0.0
    assert stopping_speed(math.inf, 1.0, 0.2) == math.inf


def test_goal_reach_speed_by_hand():
    # The goal stays outside the turning circles while d >= 2·(v/ω)·|sin e|:
    # d = 1 m, e = 30°, ω = 60°/s = π/3 rad/s gives v <= (π/3)·1 / (2·0.5) = π/3 m/s.
    omega = math.radians(60.0)
    assert goal_reach_speed(1.0, math.radians(30.0), omega) == pytest.approx(math.pi / 3)
    assert goal_reach_speed(1.0, math.radians(-90.0), omega) == pytest.approx(math.pi / 6)
    assert goal_reach_speed(1.0, 0.0, omega) == math.inf          # dead ahead
    assert goal_reach_speed(0.0, 1.0, omega) == 0.0


def test_speed_near_a_goal_off_the_nose_keeps_it_reachable():
    # Open grid, goal 1.2 m away 30° left of the nose: cruise speed would be
    # 1.524·cos 30° = 1.32 m/s (r_t = 1.26 m, the goal inside the left turning circle);
    # the limit is ω·d / (2·sin 30°) = (π/3)·1.2 = 1.257 m/s.
    grid = make_grid()
    d = VFHPlanner(Config()).decide(observe(grid, Pose(XY, XY, 0.0), goal_at(30.0, 1.2)))
    assert d.command.heading == pytest.approx(math.radians(30.0))
    assert d.command.speed == pytest.approx(math.pi / 3 * 1.2)


def test_free_distance_along_a_heading():
    dx, dy = np.array([1.0, 2.0, -1.0]), np.array([0.3, 0.0, 0.0])
    # the cell 0.3 m off the line is entered after 1 − √(0.42² − 0.3²) = 0.706 m
    assert free_distance(dx, dy, 0.0, 0.42) == pytest.approx(1.0 - math.sqrt(0.42**2 - 0.09))
    assert free_distance(dx, dy, 0.0, 0.2) == pytest.approx(2.0 - 0.2)  # 0.3 m off: clear
    assert free_distance(dx, dy, math.pi / 2, 0.42) == math.inf
    assert free_distance(np.array([0.1]), np.array([0.0]), 0.0, 0.42) == pytest.approx(-0.32)


@pytest.mark.parametrize("limit", [True, False])
def test_speed_is_limited_to_stop_short_of_an_obstacle_ahead(limit):
    # VFH, a = 0.5 m/s²: one c = 10 cell 13 cells (1.95 m) ahead gives h'_0 = 5/11·8,800 =
    # 4,000 < 4,500 (free), so VFH heads at it; it may fly only as fast as lets it stop
    # before its body (0.27 m) comes within half a cell diagonal of the cell centre,
    # D = 1.95 − 0.27 − 0.15/√2 m, after one 0.2 s period: v = 0.5·(√(0.04 + 4·D) − 0.2)
    grid = make_grid()
    grid.counts[CENTRE, CENTRE + 13] = 10
    cfg = Config.from_dict({"vehicle": {"max_accel_mps2": 0.5},
                            "planner": {"brake_limit": limit, "vfh_threshold": 4500}})
    d = VFHPlanner(cfg).decide(observe(grid, Pose(XY, XY, 0.0), goal_at(0.0)))
    assert d.command.heading == 0.0
    reach = 0.27 + 0.15 / math.sqrt(2)
    expected = 0.5 * (math.sqrt(0.04 + 4 * (1.95 - reach)) - 0.2) if limit else 1.524
    assert d.command.speed == pytest.approx(expected)


def test_trapped_at_speed_brakes_before_turning():
    grid = make_grid()
    planner = VFHPlusPlanner(Config())
    goal = goal_at(0.0)
    boxed_in(grid)
    d = planner.decide(observe(grid, Pose(XY, XY, 0.0), goal, speed=1.5))     # trapped
    assert d.trapped and d.command == Command(heading=0.0, speed=0.0)   # brake, hold
    d = planner.decide(observe(grid, Pose(XY + 0.1, XY, 0.0), goal, speed=0.5))
    assert d.record.escaping and d.command == Command(heading=0.0, speed=0.0)
    d = planner.decide(observe(grid, Pose(XY + 0.1, XY, 0.0), goal))      # stopped: now turn
    assert d.record.escaping and d.command.heading == pytest.approx(math.pi)
    assert d.command.speed == 0.0


def test_the_brake_stops_short_of_unexplored_cells_too():
    # a cell no beam has covered (not an obstacle for the histograms) 5 cells (0.75 m)
    # ahead: D = 0.75 − 0.27 − 0.15/√2 m; v = a·(√(T² + 2D/a) − T), a = 2.5, T = 0.2:
    # 0.96 m/s
    grid = make_grid()
    grid.explored[CENTRE, CENTRE + 5] = False
    d = VFHPlusPlanner(Config()).decide(observe(grid, Pose(XY, XY, 0.0), goal_at(0.0)))
    reach = 0.27 + 0.15 / math.sqrt(2)
    expected = 2.5 * (math.sqrt(0.04 + 2 * (0.75 - reach) / 2.5) - 0.2)
    assert d.command.heading == 0.0 and d.command.speed == pytest.approx(expected)
    off = VFHPlusPlanner(Config.from_dict({"planner": {"brake_unknown": False}}))
    assert off.decide(observe(grid, Pose(XY, XY, 0.0), goal_at(0.0))).command.speed == 1.524
