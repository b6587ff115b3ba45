"""VFH*: projection, costs 4.22–4.24, the search trigger and the A* look-ahead."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from helpers import CENTRE, RES, XY, observe
from helpers import open_grid as make_grid
from sonarnav.config import Config, PlannerConfig
from sonarnav.geometry import Pose, angle_diff, sector_width
from sonarnav.planning import vfh_star
from sonarnav.planning.vfh_plus import initial_cost
from sonarnav.planning.vfh_star import (
    VFHStarPlanner,
    effective_direction,
    heuristic,
    path_blocked,
    project_arc,
    project_step,
    projected_cost,
)

V, W = 1.524, math.radians(60.0)


def euler_step(pose: Pose, heading: float, d_s: float, dt: float = 1e-4):
    """The same law integrated numerically: yaw at ω towards ``heading``, fly V·cos(err)."""
    x, y, yaw, flown = pose.x, pose.y, pose.yaw, 0.0
    while flown < d_s:
        err = angle_diff(heading, yaw)
        yaw_next = yaw + max(-W * dt, min(W * dt, err))
        speed = V * max(0.0, math.cos(angle_diff(heading, yaw_next)))
        mean = yaw + 0.5 * (yaw_next - yaw)
        ds = min(speed * dt, d_s - flown)
        x, y, yaw, flown = x + ds * math.cos(mean), y + ds * math.sin(mean), yaw_next, \
            flown + ds
    return x, y, yaw


def test_projection_straight_ahead():
    p, speed = project_step(Pose(1.0, 2.0, 0.3), 0.3, 0.5, V, W)
    assert (p.x, p.y, p.yaw) == pytest.approx((1.0 + 0.5 * math.cos(0.3),
                                               2.0 + 0.5 * math.sin(0.3), 0.3))
    assert speed == pytest.approx(V)


@pytest.mark.parametrize("turn_deg", [20.0, 60.0, 89.0, 120.0, -150.0, 180.0])
def test_projection_matches_the_vehicle_law(turn_deg):
    start = Pose(0.0, 0.0, 0.4)
    heading = 0.4 + math.radians(turn_deg)
    p, _ = project_step(start, heading, 0.48, V, W)
    x, y, yaw = euler_step(start, heading, 0.48)
    assert (p.x, p.y) == pytest.approx((x, y), abs=2e-3)
    assert angle_diff(p.yaw, yaw) == pytest.approx(0.0, abs=2e-3)


def test_projection_of_a_sharp_turn_ends_mid_turn():
    # 90° left at R = V/ω = 1.455 m: the turn covers R·(1 − sin u_b) = d_s = 0.48 m,
    # so the remaining error is arcsin(1 − 0.48/R) ≈ 42.2° and k_e differs from c
    p, speed = project_step(Pose(0.0, 0.0, 0.0), math.pi / 2, 0.48, V, W)
    u_b = math.asin(1 - 0.48 / (V / W))
    assert p.yaw == pytest.approx(math.pi / 2 - u_b)
    assert speed == pytest.approx(V * math.cos(u_b))
    k_e = effective_direction(Pose(0.0, 0.0, 0.0), p)
    assert 0 < k_e < p.yaw < math.pi / 2


def test_effective_direction_in_the_map_frame():
    # eq. 4.23 without the image-coordinate sign: a step north-west is +135°
    assert effective_direction(Pose(1, 1, 0), Pose(0, 2, 0)) == pytest.approx(
        math.radians(135))


def test_projected_cost_and_heuristic_by_hand():
    p = PlannerConfig()                            # μ' = 5, 2, 2; λ = 0.8
    # depth 2, c = 10, k_t = 4, k_e = 13, θ = 40° (sector 8), c_{n−1} = 9
    cost = projected_cost(10.0, 4.0, 13.0, math.radians(40), 9.0, 2, p)
    assert cost == pytest.approx(0.8**2 * (5 * max(6, 9) + 2 * 2 + 2 * 1))   # 32.64
    h = heuristic(4.0, math.radians(40), 9.0, 2, p)
    assert h == pytest.approx(0.8**2 * (2 * 4 + 2 * 5))                     # 11.52
    assert heuristic(4.0, math.radians(40), 9.0, 0, p) == pytest.approx(2 * 4 + 2 * 5)


sector = st.floats(0.0, 71.999, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(kt=sector, c=sector, ke=sector, prev=sector, yaw=st.floats(-math.pi, math.pi),
       depth=st.integers(0, 6), mu2=st.floats(0.0, 5.0), mu3=st.floats(0.0, 5.0),
       extra=st.floats(0.001, 5.0), discount=st.floats(0.05, 1.0))
def test_heuristic_never_exceeds_the_cost_of_the_next_step(kt, c, ke, prev, yaw, depth,
                                                          mu2, mu3, extra, discount):
    p = PlannerConfig(mu1=mu2 + mu3 + extra, mu2=mu2, mu3=mu3, mu1_proj=mu2 + mu3 + extra,
                      mu2_proj=mu2, mu3_proj=mu3, discount=discount)
    h = heuristic(kt, yaw, prev, depth, p)
    if depth == 0:
        true = float(initial_cost(c, kt, yaw, prev, p))
    else:
        true = float(projected_cost(c, kt, ke, yaw, prev, depth, p))
    assert h <= true + 1e-9


@settings(max_examples=25, deadline=None)
@given(cells=st.lists(st.tuples(st.integers(-12, 12), st.integers(-12, 12)), min_size=1,
                      max_size=25),
       yaw=st.floats(-math.pi, math.pi), bearing=st.floats(-math.pi, math.pi))
def test_heuristic_is_admissible_in_real_search_trees(cells, yaw, bearing):
    # every expanded node's h is at most the cost of its cheapest child edge, hence at
    # most the true cost of any branch through it (all edge costs are >= 0)
    grid = make_grid()
    for dx, dy in cells:
        if max(abs(dx), abs(dy)) > 2:
            grid.counts[CENTRE + dy, CENTRE + dx] = 20
    cfg = Config.from_dict({"planner": {"always_search": True, "n_g": 3}})
    goal = (XY + 5 * math.cos(bearing), XY + 5 * math.sin(bearing))
    d = VFHStarPlanner(cfg).decide(observe(grid, Pose(XY, XY, yaw), goal))
    if d.record.search is None:           # boxed in: no root candidate, so no search
        assert d.trapped and d.record.candidates == []
        return
    tree = d.record.search.tree
    for i, node in enumerate(tree):
        children = [n for n in tree if n.parent == i]
        if node.expanded and children:
            assert node.h <= min(n.g for n in children) - node.g + 1e-9
        assert node.g >= 0 and node.h >= 0


def test_path_blocked_corridor():
    grid = make_grid()
    table = VFHStarPlanner(Config()).active_window(RES)
    pose, goal = Pose(XY, XY, 0.0), (XY + 5.0, XY)
    assert not path_blocked(grid, table, pose, goal, 0.42)
    grid.counts[CENTRE + 2, CENTRE + 10] = 10       # 0.3 m off the line, 1.5 m ahead
    assert path_blocked(grid, table, pose, goal, 0.42)
    assert not path_blocked(grid, table, pose, goal, 0.25)
    assert not path_blocked(grid, table, pose, (XY - 5.0, XY), 0.42)   # behind
    assert not path_blocked(grid, table, pose, (XY + 1.0, XY), 0.42)   # beyond the goal


def test_empty_grid_no_search_heads_at_goal():
    grid = make_grid()
    d = VFHStarPlanner(Config()).decide(observe(grid, Pose(XY, XY, 0.0), (XY + 3.0, XY + 4.0)))
    assert not d.searched and d.record.search is None
    assert d.command.heading == pytest.approx(math.atan2(4.0, 3.0))


def test_forced_search_in_an_empty_grid_goes_straight_to_depth_n_g():
    grid = make_grid()
    cfg = Config.from_dict({"planner": {"always_search": True}})
    d = VFHStarPlanner(cfg).decide(observe(grid, Pose(XY, XY, 0.0), (XY + 6.0, XY)))
    assert d.searched and not d.record.search.truncated
    tree, path = d.record.search.tree, d.record.search.path
    assert [tree[i].depth for i in path] == [0, 1, 2, 3, 4, 5]
    assert all(tree[i].sector == 0.0 for i in path[1:])
    assert tree[path[-1]].g == 0.0 and tree[path[-1]].goal
    assert tree[path[-1]].pose.x == pytest.approx(XY + 5 * 0.48)   # d_s = 2.4 m / 5
    assert d.command.heading == 0.0


def test_goal_within_one_step_ends_the_search_early():
    grid = make_grid()
    cfg = Config.from_dict({"planner": {"always_search": True}})
    d = VFHStarPlanner(cfg).decide(observe(grid, Pose(XY, XY, 0.0), (XY + 0.7, XY)))
    path = d.record.search.path
    assert len(path) == 2 and d.record.search.tree[path[-1]].goal


def test_wall_across_the_path_triggers_a_search_round_it():
    grid = make_grid()
    grid.counts[CENTRE - 8:CENTRE + 9, CENTRE + 10] = 20     # 2.5 m wall 1.5 m ahead
    planner = VFHStarPlanner(Config())
    d = planner.decide(observe(grid, Pose(XY, XY, 0.0), (XY + 6.0, XY)))
    assert d.searched and not d.trapped
    tree, path = d.record.search.tree, d.record.search.path
    assert tree[path[-1]].depth == 5
    assert d.record.chosen_sector == tree[path[1]].sector
    assert d.record.chosen_sector in [c for c, _ in d.record.candidates]
    gs = [tree[i].g for i in path]
    assert gs == sorted(gs)
    for i in path[1:]:
        assert tree[tree[i].parent].depth == tree[i].depth - 1
    heading = d.command.heading
    assert abs(heading) > math.radians(20)       # not into the wall


def test_search_without_a_goal_node_is_trapped(monkeypatch):
    grid = make_grid()
    grid.counts[CENTRE - 8:CENTRE + 9, CENTRE + 10] = 20
    real = vfh_star.polar_view

    def no_candidates_beyond_root(*args, **kwargs):
        view = real(*args, **kwargs)
        return type(view)(**{**view.__dict__, "candidates": ()})

    monkeypatch.setattr(vfh_star, "polar_view", no_candidates_beyond_root)
    d = VFHStarPlanner(Config()).decide(observe(grid, Pose(XY, XY, 0.0), (XY + 6.0, XY)))
    assert d.searched and d.trapped
    assert d.command.speed == 0.0 and d.command.heading == pytest.approx(math.pi)
    assert all(n.depth <= 1 for n in d.record.search.tree)


def test_expansion_cap_still_commands_a_first_step():
    grid = make_grid()
    grid.counts[CENTRE - 8:CENTRE + 9, CENTRE + 10] = 20
    cfg = Config.from_dict({"planner": {"max_expansions": 2}})
    d = VFHStarPlanner(cfg).decide(observe(grid, Pose(XY, XY, 0.0), (XY + 6.0, XY)))
    assert d.record.search.truncated and not d.trapped
    assert sum(n.expanded for n in d.record.search.tree) == 2
    assert np.isfinite(d.command.heading)
    assert d.record.chosen_sector * sector_width(72) == pytest.approx(
        d.command.heading % (2 * math.pi))


@pytest.mark.parametrize("yaw", [0.3, -0.3, 2.5, -2.5])
def test_constant_speed_step_follows_the_turning_circle(yaw):
    # at V = 1.524 m/s and 60°/s the vehicle turns on a circle of R = 1.455 m: every
    # point of the turn lies on it, and the yaw is the tangent there
    v, w = 1.524, math.pi / 3
    r = v / w
    start = Pose(0.0, 0.0, yaw)
    side = 1.0 if yaw < 0 else -1.0               # heading 0: turn towards it
    centre = (-side * r * math.sin(yaw), side * r * math.cos(yaw))
    for d_s in (0.1, 0.3, r * abs(yaw) - 1e-6):
        end, speed = project_arc(start, 0.0, d_s, v, w)
        assert math.hypot(end.x - centre[0], end.y - centre[1]) == pytest.approx(r)
        assert abs(end.yaw - yaw) == pytest.approx(d_s / r)
        assert speed == v
    # past alignment: straight along the heading for the rest of the step
    end, _ = project_arc(start, 0.0, r * abs(yaw) + 0.5, v, w)
    aligned, _ = project_arc(start, 0.0, r * abs(yaw), v, w)
    assert end.yaw == pytest.approx(0.0, abs=1e-12)
    assert (end.x - aligned.x, end.y - aligned.y) == pytest.approx((0.5, 0.0))
    assert project_step(start, 0.0, 0.3, v, w, slow_off_nose=False) == project_arc(
        start, 0.0, 0.3, v, w)
