"""Tests written against mutants that survived the mutation run (docs/mutation.md).

Each test names what it pins down: the constant-speed projection at an absolute
position and with the acceleration limit, VFH*'s nodes left from hover, VFH's record
and its threshold exactly at h'_k, the length of the trapped manoeuvre, the window-table
cache, the smoothing with l = 1 and a goal exactly at the rim of the search corridor.
"""

import itertools
import math

import numpy as np
import pytest

from helpers import CENTRE, RES, XY, goal_at, observe, open_grid
from sonarnav.config import Config, ConfigError
from sonarnav.geometry import Pose
from sonarnav.planning import make_planner, vfh_star
from sonarnav.planning.clearance import free_distance, obstacle_offsets
from sonarnav.planning.histogram import (
    ActiveWindow,
    binary_histogram,
    candidate_directions,
    enlargement_angle,
    masked_histogram,
    polar_density,
    smoothed_density,
    thresholds,
    turn_limits,
)
from sonarnav.planning.vfh_star import path_blocked, project_arc, project_step, step_length

V, W = 1.524, math.pi / 3
R = V / W                                   # 1.455 m


# --- project_arc: the thesis's constant-speed step ---------------------------------------


@pytest.mark.parametrize(("yaw", "heading"), [(1.3, 1.0), (0.7, 1.0), (-2.0, -2.9)])
def test_constant_speed_step_ends_where_the_arc_and_the_straight_put_it(yaw, heading):
    # turn by |e| = |heading − yaw| on the circle of radius R (path R·|e|), then fly
    # straight along the heading for the rest of d_s; start at (1, 2)
    e = heading - yaw
    s = math.copysign(1.0, e)
    d_s = R * abs(e) + 0.5
    end, speed = project_arc(Pose(1.0, 2.0, yaw), heading, d_s, V, W)
    x = 1.0 + s * R * (math.sin(heading) - math.sin(yaw)) + 0.5 * math.cos(heading)
    y = 2.0 + s * R * (math.cos(yaw) - math.cos(heading)) + 0.5 * math.sin(heading)
    assert (end.x, end.y, end.yaw) == pytest.approx((x, y, heading))
    assert speed == V
    # mid-turn: the end lies on the circle, R·φ = d_s along it
    end, _ = project_arc(Pose(1.0, 2.0, yaw), heading, 0.5 * R * abs(e), V, W)
    phi = 0.5 * abs(e)
    assert end.x == pytest.approx(1.0 + s * R * (math.sin(yaw + s * phi) - math.sin(yaw)))
    assert end.y == pytest.approx(2.0 + s * R * (math.cos(yaw) - math.cos(yaw + s * phi)))


def test_constant_speed_step_with_the_acceleration_limit():
    # a_max = 1 m/s²: the turn radius is V²/a = 2.32 m (wider than V/ω = 1.455 m), and the
    # end speed is at most √(v² + 2·a·d_s) from v = 0.5 m/s
    a, d_s = 1.0, 0.3
    r = V**2 / a
    end, speed = project_arc(Pose(0.0, 0.0, 0.0), 1.0, d_s, V, W, 0.5, a)
    phi = d_s / r
    assert (end.x, end.y, end.yaw) == pytest.approx((r * math.sin(phi), r * (1 - math.cos(phi)),
                                                     phi))
    assert speed == pytest.approx(math.sqrt(0.25 + 2 * a * d_s))          # 0.975 m/s
    # the limit does not bind once the vehicle could reach V: the speed stays V
    assert project_arc(Pose(0.0, 0.0, 0.0), 0.0, 1.0, V, W, 1.4, 2.5)[1] == V
    assert project_step(Pose(0.0, 0.0, 0.0), 0.0, d_s, V, W, 0.5, a, slow_off_nose=False) == \
        project_arc(Pose(0.0, 0.0, 0.0), 0.0, d_s, V, W, 0.5, a)


# --- VFH*: nodes with nothing free at their speed are left from hover ----------------------


def hover_scene(seed: int):
    """A cluttered seeded grid (6 … 13 blocks of c = 12 … 20, the 7 × 7 cells round the
    vehicle free), a yaw and a goal 5 m away."""
    rng = np.random.default_rng(seed)
    grid = open_grid()
    for _ in range(int(rng.integers(6, 14))):
        cx, cy = rng.integers(-12, 13, size=2)
        w, h = rng.integers(1, 5, size=2)
        grid.counts[CENTRE + cy:CENTRE + cy + h, CENTRE + cx:CENTRE + cx + w] = \
            rng.integers(12, 21)
    grid.counts[CENTRE - 3:CENTRE + 4, CENTRE - 3:CENTRE + 4] = 0
    yaw = float(rng.uniform(-math.pi, math.pi))
    return grid, Pose(XY, XY, yaw), goal_at(float(rng.uniform(-180, 180)), 5.0)


def test_nodes_with_nothing_free_at_speed_are_left_from_hover(monkeypatch):
    # d_s = 0.48 m, a_max = 0.5 m/s²: from hover a step ends at most √(2·a·d_s) = 0.69 m/s,
    # so every depth-1 node flies slower than that. A node whose mask leaves no candidate
    # at its speed is looked at again at r_t = 0, recorded as braked, and its children
    # are projected from speed 0 (so they too fly at most 0.69 m/s)
    calls = []
    real = vfh_star.polar_view

    def spy(grid_, table, pose, goal, speed, config, tau, previous_binary):
        view = real(grid_, table, pose, goal, speed, config, tau, previous_binary)
        calls.append(((pose.x, pose.y, pose.yaw), speed, len(view.candidates)))
        return view

    monkeypatch.setattr(vfh_star, "polar_view", spy)
    cfg = Config.from_dict({"planner": {"always_search": True, "n_g": 3, "step_m": 0.48},
                            "vehicle": {"max_accel_mps2": 0.5}})
    from_hover = math.sqrt(2 * 0.5 * 0.48)
    braked = children = 0
    for seed in range(5000, 5030):
        grid, pose, goal = hover_scene(seed)
        calls.clear()
        planner = make_planner("vfh-star", cfg)
        planner.reset(np.random.default_rng(0))
        d = planner.decide(observe(grid, pose, goal))
        if d.record.search is None:
            continue
        tree = d.record.search.tree
        seen: dict = {}
        for key, speed, n in calls:
            seen.setdefault(key, []).append((speed, n))
        for node in tree[1:]:
            views = seen.get((node.pose.x, node.pose.y, node.pose.yaw), [])
            assert node.expanded == bool(views)
            if not node.expanded:
                continue
            if node.braked:
                braked += 1
                assert views[0][0] > 0 and views[0][1] == 0    # nothing free at speed:
                assert len(views) == 2 and views[1][0] == 0.0  # looked at again from hover
            else:
                assert len(views) == 1 and views[0][1] > 0
            if node.depth == 1 or tree[node.parent].braked:
                assert views[0][0] <= from_hover + 1e-12
                children += tree[node.parent].braked
    assert braked >= 10 and children >= 5


# --- VFH: the record and the threshold exactly at h'_k -------------------------------------


def test_vfh_records_its_histograms_and_blocks_only_above_its_threshold():
    # one c = 20 cell 8 cells east: m = 400·(257 − 64) = 77,200 in sector 0 (h_0);
    # smoothed, sector 4 keeps 1/11 of it. With the threshold exactly h'_4, sector 4 is
    # free (blocked only where h'_k > threshold) and sectors 0 … 3 stay blocked
    grid = open_grid()
    grid.counts[CENTRE, CENTRE + 8] = 20
    d = make_planner("vfh", Config.from_dict({"planner": {"vfh_threshold": 4500}})).decide(
        observe(grid, Pose(XY, XY, 0.0), goal_at(5.0)))
    h = d.record.histograms
    assert h.thresholds == (4500.0,) and h.target_sector == pytest.approx(1.0)
    assert h.density[0] == 77200.0 and np.count_nonzero(h.density) == 1
    assert h.magnitudes.dtype == np.float32 and h.magnitudes[16, 24] == 77200.0
    assert np.count_nonzero(h.magnitudes) == 1
    np.testing.assert_array_equal(h.masked, h.binary)
    at = float(h.primary[4])
    assert at == pytest.approx(77200 / 11)
    d = make_planner("vfh", Config.from_dict({"planner": {"vfh_threshold": at}})).decide(
        observe(grid, Pose(XY, XY, 0.0), goal_at(5.0)))
    assert sorted(np.flatnonzero(d.record.histograms.binary) % 72) == [0, 1, 2, 3, 69, 70, 71]


# --- the trapped manoeuvre lasts a known number of decisions -------------------------------


@pytest.mark.parametrize("name", ["vfh", "vfh-plus", "vfh-star"])
def test_the_trapped_manoeuvre_gives_up_after_its_decision_budget(name):
    # boxed in at hover, the vehicle never turns (its yaw stays put): the manoeuvre runs
    # for ceil((v_max/a_max + π/ω_max) / T) + 2 = ceil((0.6096 + 3) / 0.2) + 2 = 21
    # decisions, then the planner finds itself trapped again and starts a new one
    grid = open_grid()
    for ix in range(CENTRE - 3, CENTRE + 4):
        for iy in range(CENTRE - 3, CENTRE + 4):
            if max(abs(ix - CENTRE), abs(iy - CENTRE)) == 3:
                grid.counts[iy, ix] = 20
    planner = make_planner(name, Config())
    planner.reset(np.random.default_rng(0))
    trapped = [planner.decide(observe(grid, Pose(XY, XY, 0.4), goal_at(0.0))).trapped
               for _ in range(45)]
    assert [i for i, t in enumerate(trapped) if t] == [0, 21, 42]


# --- the window tables are cached per parameter set ----------------------------------------


def test_window_tables_are_rebuilt_only_when_a_parameter_changes():
    table = ActiveWindow.build(33, 72, 0.15, 0.42)
    assert table.matches(33, 72, 0.15, 0.42)
    assert not table.matches(33, 72, 0.10, 0.42)
    assert not table.matches(33, 72, 0.15, 0.50)
    assert not table.matches(31, 72, 0.15, 0.42)
    assert not table.matches(33, 36, 0.15, 0.42)
    planner = make_planner("vfh-plus", Config())
    first = planner.active_window(0.15)
    assert planner.active_window(0.15) is first
    other = planner.active_window(0.10)
    assert other is not first and other.resolution == 0.10


# --- smoothing with l = 1, and a bad l ------------------------------------------------------


def test_smoothing_with_l_one_divides_by_three_and_l_zero_is_refused():
    h = np.zeros(72)
    h[[0, 10]] = [3.0, 6.0]
    np.testing.assert_allclose(smoothed_density(h, 1), h / 3)   # weight 1 over 2l + 1 = 3
    with pytest.raises(ValueError, match="smoothing l must be >= 1, got 0"):
        smoothed_density(h, 0)


# --- a goal exactly at the rim of the first enlarged cell -----------------------------------


def test_a_goal_exactly_where_the_path_meets_the_enlarged_cell_counts_as_blocked():
    # path_blocked: the enlarged cell is "between" the vehicle and a goal no nearer than
    # where the straight path enters it (free distance <= goal distance)
    grid = open_grid()
    grid.counts[CENTRE, CENTRE + 10] = 20
    planner = make_planner("vfh-star", Config())
    table = planner.active_window(RES)
    pose = Pose(XY, XY, 0.0)
    dx, dy = obstacle_offsets(grid.window(XY, XY, table.size), grid.threshold, table, pose,
                              grid.geometry)
    rim = free_distance(dx, dy, 0.0, 0.42)
    assert rim == pytest.approx(1.5 - 0.42)
    gx = XY + rim
    while pose.distance_to((gx, XY)) < rim:           # the float goal exactly at the rim
        gx = math.nextafter(gx, math.inf)
    while pose.distance_to((gx, XY)) > rim:
        gx = math.nextafter(gx, -math.inf)
    assert pose.distance_to((gx, XY)) == rim
    assert path_blocked(grid, table, pose, (gx, XY), 0.42)
    assert not path_blocked(grid, table, pose, (math.nextafter(gx, -math.inf), XY), 0.42)


def test_polar_density_has_one_entry_per_sector_even_where_no_cell_lies():
    # a 5 × 5 window holds cell centres in only a few of 360 sectors: h_k is still (K,)
    table = ActiveWindow.build(5, 360, 0.15, 0.42)
    m = np.zeros((5, 5))
    m[2, 3] = 7.0                                  # the cell east of the vehicle: sector 0
    h = polar_density(m, table)
    assert h.shape == (360,) and h[0] == 7.0 and h.sum() == 7.0


# --- what a decision records -----------------------------------------------------------------


def wall_scene():
    grid = open_grid()
    grid.counts[CENTRE - 8:CENTRE + 9, CENTRE + 10] = 20     # 2.5 m wall 1.5 m ahead
    return grid, Pose(XY, XY, 0.0), (XY + 6.0, XY)


@pytest.mark.parametrize("name", ["vfh", "vfh-plus", "vfh-star"])
def test_a_decision_records_its_inputs_and_direction(name):
    grid, pose, goal = wall_scene()
    planner = make_planner(name, Config())
    planner.reset(np.random.default_rng(0))
    d = planner.decide(observe(grid, pose, goal, speed=0.4))
    r = d.record
    assert d.trapped is False and d.direction == d.command.heading
    assert r.pose == pose and r.goal == goal and r.resolution == RES
    assert r.r_obs == pytest.approx(0.42) and r.speed == 0.4 and r.escaping is False
    assert r.histograms.target_sector == 0.0
    assert r.histograms.magnitudes.dtype == np.float32
    assert r.histograms.magnitudes.max() == 400.0 * (257 - 100)           # c = 20, d = 10
    assert r.histograms.binary.dtype == bool
    assert d.searched is (name == "vfh-star")


def test_the_search_record_of_vfh_star():
    # the root: depth 0, no parent, no sector, h of 4.24 at depth 0 (the unprimed weights),
    # expanded, not a goal; every other node's h is 4.24 at its depth (0 at goal nodes);
    # the step length d_s = 2.4 m / 5
    from sonarnav.planning.histogram_planner import target_sector
    from sonarnav.planning.vfh_star import heuristic

    grid, pose, goal = wall_scene()
    cfg = Config()
    d = make_planner("vfh-star", cfg).decide(observe(grid, pose, goal))
    search = d.record.search
    assert search.step_m == pytest.approx(0.48) and search.truncated is False
    root = search.tree[0]
    assert (root.depth, root.parent, root.sector, root.effective_sector) == (0, -1, None, None)
    assert root.goal is False and root.expanded is True and root.braked is False
    assert root.g == 0.0 and root.h == pytest.approx(heuristic(0.0, 0.0, 0.0, 0, cfg.planner))
    assert root.h == pytest.approx(0.0)
    for node in search.tree[1:]:
        expected = 0.0 if node.goal else heuristic(target_sector(node.pose, goal, 72),
                                                   node.pose.yaw, node.sector, node.depth,
                                                   cfg.planner)
        assert node.h == pytest.approx(expected, abs=1e-12)
    # a yaw off the target gives the root a positive h: μ2·Δ(k_t, θ/α) + μ3·Δ(k_t, k_d)
    d = make_planner("vfh-star", cfg).decide(observe(grid, Pose(XY, XY, 0.5), goal))
    root = d.record.search.tree[0]
    theta = 0.5 / (2 * math.pi / 72)
    assert root.h == pytest.approx(2 * theta + 2 * theta)


def test_astar_expands_in_order_of_f_and_stops_at_the_least_f():
    # with an admissible, consistent h (4.24) the expanded nodes' f = g + h never
    # decrease, and no node left open has a smaller f than the goal returned
    from test_planner_oracles import SEEDS, random_scene

    cfg = Config.from_dict({"planner": {"always_search": True, "n_g": 3}})
    checked = 0
    for seed in SEEDS:
        grid, pose, speed, goal = random_scene(seed)
        d = make_planner("vfh-star", cfg).decide(observe(grid, pose, goal, speed=speed))
        if d.record.search is None:
            continue
        tree = d.record.search.tree
        order = list(dict.fromkeys(n.parent for n in tree[1:]))    # parents, as expanded
        f = [tree[i].g + tree[i].h for i in order]
        assert all(b >= a - 1e-9 for a, b in itertools.pairwise(f))
        end = tree[d.record.search.path[-1]]
        assert all(n.g + n.h >= end.g - 1e-9 for n in tree if not n.expanded)
        checked += len(order) > 2
    assert checked >= 20


def test_the_expansion_cap_returns_the_open_node_of_least_f():
    grid, pose, goal = wall_scene()
    cfg = Config.from_dict({"planner": {"max_expansions": 3}})
    d = make_planner("vfh-star", cfg).decide(observe(grid, pose, goal))
    search = d.record.search
    assert search.truncated is True
    tree = search.tree
    best = min((n.g + n.h, i) for i, n in enumerate(tree) if not n.expanded)[1]
    assert search.path[-1] == best and not tree[best].goal


def test_a_search_without_a_goal_node_is_not_truncated(monkeypatch):
    grid, pose, goal = wall_scene()
    real = vfh_star.polar_view

    def no_candidates_beyond_root(*args, **kwargs):
        view = real(*args, **kwargs)
        return type(view)(**{**view.__dict__, "candidates": ()})

    monkeypatch.setattr(vfh_star, "polar_view", no_candidates_beyond_root)
    d = make_planner("vfh-star", Config()).decide(observe(grid, pose, goal))
    assert d.trapped and d.record.search.truncated is False and d.record.search.path == ()


def test_the_root_of_the_search_keeps_the_planners_hysteresis():
    # τ = 5,000 / 10,000; a c = 10 cell east at 12 cells (11,300: blocked) then at 13
    # cells (8,800: between the thresholds, kept blocked by 4.13). The search starts from
    # that root view: its first steps are the root's candidates, not k_t = 0
    grid = open_grid()
    cfg = Config.from_dict({"planner": {"always_search": True, "tau_low": 5000,
                                        "tau_high": 10000}})
    planner = make_planner("vfh-star", cfg)
    planner.reset(np.random.default_rng(0))
    pose, goal = Pose(XY, XY, 0.0), goal_at(0.0)
    for cells in (12, 13):
        grid.counts[CENTRE, CENTRE + 1:] = 0
        grid.counts[CENTRE, CENTRE + cells] = 10
        d = planner.decide(observe(grid, pose, goal))
    assert d.record.histograms.binary[0] and d.record.histograms.primary[0] == 8800.0
    tree = d.record.search.tree
    firsts = sorted(n.sector for n in tree if n.parent == 0)
    assert firsts == sorted(c for c, _ in d.record.candidates) and 0.0 not in firsts


def test_step_length_is_the_configured_one_when_set():
    table = ActiveWindow.build(33, 72, 0.15, 0.42)
    from sonarnav.config import PlannerConfig

    assert step_length(PlannerConfig(step_m=0.5), table) == 0.5
    assert step_length(PlannerConfig(step_m=1.5), table) == 1.5
    assert step_length(PlannerConfig(), table) == pytest.approx(2.4 / 5)


def test_project_step_with_the_acceleration_limit_and_a_small_turn():
    # the cruise law (slow_off_nose): a_max = 2 m/s², from 0.5 m/s over 0.3 m the end speed
    # is √(0.25 + 2·2·0.3) = 1.204 m/s (below V); a_max = 1: turning radius V²/a = 2.32 m
    _, speed = project_step(Pose(0.0, 0.0, 0.0), 0.0, 0.3, V, W, 0.5, 2.0)
    assert speed == pytest.approx(math.sqrt(0.25 + 1.2))
    _, speed = project_arc(Pose(0.0, 0.0, 0.0), 0.0, 0.3, V, W, 0.5, 2.0)
    assert speed == pytest.approx(math.sqrt(0.25 + 1.2))
    r = V**2 / 1.0
    end, _ = project_step(Pose(0.0, 0.0, 0.0), 1.0, 0.3, V, W, None, 1.0)
    u_b = math.asin(math.sin(1.0) - 0.3 / r)                 # still turning after 0.3 m
    assert end.yaw == pytest.approx(1.0 - u_b)
    # a 5° turn (R·sin 5° = 0.127 m of turn) then straight: against a fine integration
    heading, d_s = math.radians(5.0), 0.48
    end, _ = project_step(Pose(0.0, 0.0, 0.0), heading, d_s, V, W)
    x = y = yaw = flown = 0.0
    dt = 1e-5
    while flown < d_s:
        err = heading - yaw
        yaw_next = yaw + max(-W * dt, min(W * dt, err))
        ds = min(V * math.cos(heading - yaw_next) * dt, d_s - flown)
        mean = 0.5 * (yaw + yaw_next)
        x, y, yaw, flown = x + ds * math.cos(mean), y + ds * math.sin(mean), yaw_next, flown + ds
    assert (end.x, end.y) == pytest.approx((x, y), abs=1e-4)
    assert end.yaw == pytest.approx(heading)


# --- the histogram steps at their boundaries -------------------------------------------------


def test_turn_limits_boundaries():
    # a cell straight ahead inside both circles counts for both sides: spans 0
    assert turn_limits(np.array([0.5]), np.array([0.0]), 0.0, 1.0, 0.3) == (0.0, 0.0)
    # exactly at r_t + r_obs from the centre (d² = 2.25 = (1 + 0.5)²) is not inside
    assert turn_limits(np.array([1.5]), np.array([1.0]), 0.0, 1.0, 0.5) == (math.pi, math.pi)
    assert turn_limits(np.array([1.5]), np.array([-1.0]), 0.0, 1.0, 0.5) == (math.pi, math.pi)


def test_candidates_at_the_borders_of_an_opening():
    free = np.zeros(72, bool)
    free[10:28] = True                  # exactly s_max = 18 sectors: borders 9.5 and 27.5
    # the target inside an opening of exactly s_max is a candidate too
    assert candidate_directions(free, 20.0, 18) == [18.5, 20.0]
    free = np.zeros(72, bool)
    free[10:41] = True                  # 31 sectors: borders 9.5 and 40.5
    assert candidate_directions(free, 9.5, 18) == [18.5, 31.5, 9.5]      # on the border
    assert candidate_directions(free, 40.5, 18) == [18.5, 31.5, 40.5]
    assert candidate_directions(free, 40.6, 18) == [18.5, 31.5]


def test_thresholds_floor_and_message():
    # with a window of 11 cells (d_max = 5, a = 26) the stopping distance of 7.9 cells lies
    # outside it: τ_high = c²·max(a − b·d², 1) = 100
    tau = thresholds(Config().with_overrides(["planner.window_cells=11"]), 0.2)
    assert tau.high == 100.0 and tau.low == 50.0
    with pytest.raises(ConfigError, match=r"19413\.5, derived when 0\)"):
        thresholds(Config().with_overrides(["planner.tau_low=30000"]), 0.2)


def test_enlargement_angle_is_a_float_for_a_scalar():
    assert isinstance(enlargement_angle(0.84, 0.42), float)
    assert isinstance(enlargement_angle(np.array([0.84]), 0.42), np.ndarray)


def test_active_window_parameter_checks():
    small = ActiveWindow.build(3, 1, 0.15, 0.0)         # the smallest accepted: 3 cells,
    assert small.incidence.shape == (9, 1)              # one sector, r_obs = 0
    assert ActiveWindow.build(33, 72, 0.15, 0.45).gamma[16 + 6, 16] == pytest.approx(
        math.pi / 6)
    with pytest.raises(ValueError, match="n_sectors must be >= 1, got 0"):
        ActiveWindow.build(33, 0, 0.15, 0.42)
    with pytest.raises(ValueError, match="resolution must be > 0 m"):
        ActiveWindow.build(33, 72, 0.0, 0.42)
    with pytest.raises(ValueError, match="resolution must be > 0 m"):
        ActiveWindow.build(33, 72, 0.15, -0.1)


# --- the trapped manoeuvre in detail --------------------------------------------------------


def boxed_grid():
    grid = open_grid()
    for ix in range(CENTRE - 3, CENTRE + 4):
        for iy in range(CENTRE - 3, CENTRE + 4):
            if max(abs(ix - CENTRE), abs(iy - CENTRE)) == 3:
                grid.counts[iy, ix] = 20
    return grid


def test_the_trapped_manoeuvre_stopping_speed_tolerance_and_record():
    grid = boxed_grid()
    planner = make_planner("vfh-plus", Config())
    planner.reset(np.random.default_rng(0))
    goal = goal_at(0.0)
    d = planner.decide(observe(grid, Pose(XY, XY, 0.0), goal, speed=1.0))
    assert d.trapped and d.direction is None and d.command.heading == 0.0   # brake first
    # 0.05 m/s counts as stopped: the yaw in place begins
    d = planner.decide(observe(grid, Pose(XY, XY, 0.0), goal, speed=0.05))
    assert d.record.escaping and d.command.heading == pytest.approx(math.pi)
    # once turning, a little drift does not bring the braking back
    d = planner.decide(observe(grid, Pose(XY, XY, 1.0), goal, speed=0.2))
    assert d.command.heading == pytest.approx(math.pi)
    # the obstacles vanish: the manoeuvre still runs, and no sector is recorded as chosen
    clear = open_grid()
    d = planner.decide(observe(clear, Pose(XY, XY, 2.0), goal))
    assert d.record.escaping and d.record.chosen_sector is None and d.direction is None
    assert d.record.candidates != []
    # one sector (5°) short of the turn heading is not done yet (tolerance half a sector)
    d = planner.decide(observe(clear, Pose(XY, XY, math.pi - math.radians(5.0)), goal))
    assert d.record.escaping
    d = planner.decide(observe(clear, Pose(XY, XY, math.pi - math.radians(2.0)), goal))
    assert not d.record.escaping and d.record.chosen_sector == 0.0


def test_the_previous_direction_is_the_last_command():
    # empty grid, goal at 40° (sector 8): the first decision commands 40°; at the same
    # pose (yaw 0) the second's g0 = 5·0 + 2·Δ(8, 0) + 2·Δ(8, k_{d,n−1} = 8) = 16
    grid = open_grid()
    planner = make_planner("vfh-plus", Config())
    planner.reset(np.random.default_rng(0))
    obs = observe(grid, Pose(XY, XY, 0.0), goal_at(40.0))
    first = planner.decide(obs)
    assert first.record.candidates == [(pytest.approx(8.0), pytest.approx(32.0))]
    second = planner.decide(obs)
    assert second.record.candidates == [(pytest.approx(8.0), pytest.approx(16.0))]


def test_thresholds_are_cached_per_period():
    planner = make_planner("vfh-plus", Config())
    first = planner.thresholds(0.2)
    assert planner.thresholds(0.2) is first
    assert planner.thresholds(0.1) == thresholds(Config(), 0.1) != first


def test_binary_and_masked_histograms_are_boolean_whatever_the_input_type():
    # 0/1 integer histograms (e.g. loaded from a file) give boolean results, as True/False
    previous = np.array([1, 0, 1, 0])
    got = binary_histogram(np.array([7.0, 7.0, 12.0, 3.0]), 5.0, 10.0, previous)
    assert got.dtype == bool and got.tolist() == [True, False, True, False]
    masked = masked_histogram(np.array([0, 1] * 36), 0.0, math.pi, math.pi)
    assert masked.dtype == bool and masked.tolist() == [False, True] * 36
    assert sorted(candidate_directions(~masked, 0.0, 18)) == [float(k) for k in range(0, 72, 2)]
