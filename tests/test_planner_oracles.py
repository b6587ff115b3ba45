"""Oracles and boundary cases for the VFH family (thesis eq. 4.13–4.24).

* An exhaustive enumeration of the VFH* look-ahead tree (every branch to depth n_g,
  with the same edge costs 4.20/4.22) against which the A* choice must be minimal.
* Candidate choices of VFH and VFH+ where the least-cost candidate is not listed first.
* The effective direction k_e of 4.22–4.23 changing a projected cost.
* Multi-obstacle turning limits (4.14–4.17), hand-computed.
* The hysteresis of 4.13 exactly at τ_low and τ_high, and at projected VFH* nodes.
* The r_obs width of the VFH* search trigger.
"""

import math

import numpy as np
import pytest

from helpers import CENTRE, RES, XY, goal_at, observe, open_grid
from sonarnav.config import Config
from sonarnav.geometry import Pose, fractional_sector, sector_angle, sector_delta
from sonarnav.planning import make_planner, vfh_star
from sonarnav.planning.histogram import binary_histogram, masked_histogram, turn_limits
from sonarnav.planning.vfh_plus import initial_cost, polar_view
from sonarnav.planning.vfh_star import (
    effective_direction,
    path_blocked,
    project_step,
    projected_cost,
    step_length,
)

K = 72


# --- the VFH* search against an exhaustive enumeration ---------------------------------


def enumerate_branches(planner, observation,
                       edges: dict | None = None) -> dict[tuple[float, ...], float]:
    """Every branch of the VFH* look-ahead tree and its total cost g (sector units).

    Depth-first over *all* candidates at every node, no pruning and no ordering: a branch
    ends at a goal node (depth n_g, or within max(goal tolerance, d_s) of the goal); a
    node with no candidate even at hover is a dead end and gives no branch. The edge
    costs are eq. 4.20 from the root and eq. 4.22 below it (k_e from the projected
    poses, 4.23); each node's view starts its hysteresis (4.13) from its parent's binary
    histogram, the root's from all free (a planner just reset). ``edges``, if given, gets
    the cost of every edge, keyed by the branch prefix that ends with it.
    """
    cfg = planner.config
    p, v = cfg.planner, cfg.vehicle
    grid, goal, pose = observation.grid, observation.goal, observation.pose
    table = planner.active_window(grid.geometry.resolution)
    tau = planner.thresholds(observation.period_s)
    d_s = step_length(p, table)
    goal_radius = max(observation.goal_tolerance_m, d_s)
    previous = fractional_sector(pose.yaw, p.n_sectors)   # k_{d,n−1} after a reset: the yaw
    hover_nodes = getattr(p, "hover_nodes", True)
    branches: dict[tuple[float, ...], float] = {}

    def grow(node: Pose, speed: float, depth: int, came_by: float | None, hysteresis,
             g: float, chain: tuple[float, ...]) -> None:
        view = polar_view(grid, table, node, goal, speed, cfg, tau, hysteresis)
        if depth > 0 and not view.candidates and speed > 0 and hover_nodes:
            speed = 0.0                                   # brake at the node, leave from hover
            view = polar_view(grid, table, node, goal, 0.0, cfg, tau, hysteresis)
        for c in view.candidates:
            child, child_speed = project_step(node, sector_angle(c, K), d_s, v.max_speed_mps,
                                              v.max_yaw_rate, speed, v.max_accel_mps2,
                                              slow_off_nose=p.slow_off_nose)
            if depth == 0:
                cost = float(initial_cost(c, view.target_sector, node.yaw, previous, p))
            else:
                ke = fractional_sector(effective_direction(node, child), K)
                cost = float(projected_cost(c, view.target_sector, ke, node.yaw, came_by,
                                            depth, p))
            if edges is not None:
                edges[(*chain, c)] = cost
            if depth + 1 >= p.n_g or child.distance_to(goal) <= goal_radius:
                branches[(*chain, c)] = g + cost
            else:
                grow(child, child_speed, depth + 1, c, view.binary, g + cost, (*chain, c))

    grow(pose, observation.state.speed, 0, None, None, 0.0, ())
    return branches


def random_scene(seed: int):
    """A seeded random certainty grid (blobs and short walls of c = 10 … 20, plenty of them
    between the hysteresis thresholds; the 7 × 7 cells round the vehicle left free) and a
    pose, speed and goal in it."""
    rng = np.random.default_rng(seed)
    grid = open_grid()
    for _ in range(int(rng.integers(4, 10))):
        cx, cy = rng.integers(-14, 15, size=2)
        w, h = rng.integers(1, 4, size=2)
        if rng.random() < 0.3:                            # a short wall
            along_x = rng.random() < 0.5
            length = int(rng.integers(4, 9))
            w, h = (length, 1) if along_x else (1, length)
        grid.counts[CENTRE + cy:CENTRE + cy + h, CENTRE + cx:CENTRE + cx + w] = \
            rng.integers(10, 21)
    grid.counts[CENTRE - 3:CENTRE + 4, CENTRE - 3:CENTRE + 4] = 0
    yaw = float(rng.uniform(-math.pi, math.pi))
    speed = float(rng.choice([0.0, rng.uniform(0.3, 1.5)]))
    goal = goal_at(float(rng.uniform(-180, 180)), float(rng.uniform(1.5, 6.0)))
    return grid, Pose(XY, XY, yaw), speed, goal


SEEDS = range(40)


def chain_of(tree, path) -> tuple[float, ...]:
    return tuple(tree[i].sector for i in path[1:])


@pytest.mark.parametrize(("n_g", "slow_off_nose"), [(2, True), (3, True), (3, False)])
@pytest.mark.parametrize("seed", SEEDS)
def test_astar_returns_a_least_cost_branch_of_the_whole_tree(seed, n_g, slow_off_nose):
    # slow_off_nose=False: the thesis's constant-speed step (project_arc) in the search
    grid, pose, speed, goal = random_scene(seed)
    cfg = Config.from_dict({"planner": {"always_search": True, "n_g": n_g,
                                        "slow_off_nose": slow_off_nose,
                                        "max_expansions": 100_000}})
    planner = make_planner("vfh-star", cfg)
    planner.reset(np.random.default_rng(0))
    observation = observe(grid, pose, goal, speed=speed)
    decision = planner.decide(observation)
    branches = enumerate_branches(make_planner("vfh-star", cfg), observation)
    search = decision.record.search
    if not branches:
        assert decision.trapped
        return
    assert search is not None and not search.truncated
    best = min(branches.values())
    chain = chain_of(search.tree, search.path)
    end = search.tree[search.path[-1]]
    assert end.goal
    assert chain in branches                            # a complete branch of the tree ...
    assert end.g == pytest.approx(branches[chain], abs=1e-9)   # ... with the same costs
    assert end.g == pytest.approx(best, abs=1e-9)       # ... and of least total cost
    firsts = {b[0] for b, g in branches.items() if g <= best + 1e-9}
    assert decision.record.chosen_sector in firsts
    assert decision.command.heading == pytest.approx(
        sector_angle(decision.record.chosen_sector, K))


def greedy_branch(edges, branches) -> tuple[float, ...]:
    """The branch that takes the cheapest edge at every node (first listed on ties)."""
    chain: tuple[float, ...] = ()
    while chain not in branches:
        children = [e for e in edges if len(e) == len(chain) + 1 and e[:-1] == chain]
        if not children:
            return chain                                  # a dead end
        chain = min(children, key=edges.get)
    return chain


def test_the_oracle_scenes_are_not_trivial():
    # the oracle would prove little if every tree were a chain, or if taking the cheapest
    # edge at each node always gave the cheapest branch: count the scenes with a choice
    # at the root, and those where the greedy descent is strictly worse than the best
    choices = greedy_loses = 0
    for n_g in (2, 3):
        cfg = Config.from_dict({"planner": {"always_search": True, "n_g": n_g}})
        for seed in SEEDS:
            grid, pose, speed, goal = random_scene(seed)
            edges: dict = {}
            branches = enumerate_branches(make_planner("vfh-star", cfg),
                                          observe(grid, pose, goal, speed=speed), edges)
            if len({b[0] for b in branches}) > 1:
                choices += 1
            greedy = greedy_branch(edges, branches)
            if branches and branches.get(greedy, math.inf) > min(branches.values()) + 1e-9:
                greedy_loses += 1
    assert choices >= 50 and greedy_loses >= 10


# --- candidate choice: the least-cost candidate is not the first one listed ------------


@pytest.mark.parametrize(("name", "bearing", "chosen"), [
    ("vfh", 150.0, 30.0),           # k_t = 30 inside the wide opening: listed third
    ("vfh", 350.0, 58.5),           # k_t = 70 blocked: c_l = 58.5 (Δ 11.5) beats c_r (15.5)
    ("vfh-plus", 150.0, 30.0),
    ("vfh-plus", 350.0, 58.5),
    ("vfh-star", 150.0, 30.0),      # nothing between the vehicle and the goal: VFH+ choice
])
def test_the_least_cost_candidate_is_chosen_wherever_it_is_listed(name, bearing, chosen):
    # one c = 20 cell 8 cells east (1.2 m): sectors 68 … 4 blocked for VFH (vfh_threshold
    # 4,500, as in test_vfh) and for VFH+ (γ = arcsin(0.42 / 1.2) = 20.5°); one wide
    # opening 5 … 67 whose candidates are listed c_r = 13.5, c_l = 58.5, then k_t.
    # VFH+ costs, yaw 0 and no previous direction: g0 = 5·Δ(c, k_t) + 4·Δ(c, 0):
    # k_t = 30: 13.5 → 136.5, 58.5 → 196.5, 30 → 120; k_t = 70: 13.5 → 131.5, 58.5 → 111.5
    grid = open_grid()
    grid.counts[CENTRE, CENTRE + 8] = 20
    cfg = Config.from_dict({"planner": {"vfh_threshold": 4500}})
    planner = make_planner(name, cfg)
    planner.reset(np.random.default_rng(0))
    d = planner.decide(observe(grid, Pose(XY, XY, 0.0), goal_at(bearing)))
    listed = [c for c, _ in d.record.candidates]
    assert listed[0] == 13.5 and listed[0] != pytest.approx(chosen)
    assert chosen in [pytest.approx(c) for c in listed[1:]]
    assert d.record.chosen_sector == pytest.approx(chosen)
    assert min(d.record.candidates, key=lambda item: item[1])[0] == pytest.approx(chosen)
    assert not d.searched
    if name != "vfh":
        costs = dict(d.record.candidates)
        kt = 30.0 if bearing == 150.0 else 70.0
        for c in listed:
            assert costs[c] == pytest.approx(5 * sector_delta(c, kt, K) + 4 * min(c, 72 - c))


# --- k_e of eq. 4.23 in the projected cost 4.22 ----------------------------------------


def test_the_effective_direction_raises_the_cost_of_a_turn_still_under_way():
    # hovering east, goal 5 m due north, nothing mapped: every node has one candidate,
    # the target direction. The step from the root ends mid-turn (90° at R = 1.455 m
    # needs more than d_s = 0.48 m), yaw ≈ 48°; from there the vehicle still turns, so
    # the next step's direction k_e lags the candidate c (≈ k_t): 4.22 charges
    # μ1'·max{Δ(c, k_t), Δ(k_e, k_t)} = μ1'·Δ(k_e, k_t), not μ1'·Δ(c, k_t) ≈ 0
    cfg = Config.from_dict({"planner": {"always_search": True}})
    p = cfg.planner
    grid = open_grid()
    planner = make_planner("vfh-star", cfg)
    planner.reset(np.random.default_rng(0))
    goal = (XY, XY + 5.0)
    d = planner.decide(observe(grid, Pose(XY, XY, 0.0), goal))
    tree, path = d.record.search.tree, d.record.search.path
    root, first, second = (tree[i] for i in path[:3])
    assert root.pose.yaw == 0.0 and first.pose.yaw == pytest.approx(math.radians(47.9), abs=0.01)
    # the root's edge: eq. 4.20 (k_e plays no part)
    assert first.sector == 18.0
    assert first.g == pytest.approx(float(initial_cost(18.0, 18.0, 0.0, 0.0, p)))
    kt = fractional_sector(first.pose.bearing_to(goal), K)
    ke = fractional_sector(effective_direction(first.pose, second.pose), K)
    assert second.sector == pytest.approx(kt)
    assert second.effective_sector == pytest.approx(ke)
    assert sector_delta(ke, kt, K) > sector_delta(second.sector, kt, K) + 3   # k_e lags c
    with_ke = float(projected_cost(second.sector, kt, ke, first.pose.yaw, first.sector, 1, p))
    with_c = float(projected_cost(second.sector, kt, second.sector, first.pose.yaw,
                                  first.sector, 1, p))
    assert with_ke - with_c == pytest.approx(0.8 * 5 * (sector_delta(ke, kt, K)
                                                        - sector_delta(second.sector, kt, K)))
    assert second.g - first.g == pytest.approx(with_ke)
    assert second.g - first.g > with_c + 10


# --- turning limits: the nearest blocking obstacle on each side (4.14–4.17) ------------


@pytest.mark.parametrize(("cells", "left", "right"), [
    # heading east, r_t = 1 m, r_obs = 0.3 m: centres (0, 1) left and (0, −1) right, reach
    # (r_t + r_obs)² = 1.69. On the left A (0.5, 1) (d_l² = 0.25, β = 63.4°, 1.12 m away)
    # and B (1, 1.5) (d_l² = 1.25, β = 56.3°, 1.80 m away): B, the farther one, is
    # nearer the heading and sets φ_l. D (2, 0.5) lies nearer the heading still (14°) but
    # outside the circle (d_l² = 4.25). On the right E (0.5, −1) (63.4°, 1.12 m) and
    # H (1, −1.5) (56.3°, 1.80 m): H sets φ_r; F (1.2, −1.6) (53.1°) is outside (1.8).
    ([(0.5, 1.0), (1.0, 1.5), (2.0, 0.5), (0.5, -1.0), (1.0, -1.5), (1.2, -1.6)],
     math.atan2(1.5, 1.0), math.atan2(1.5, 1.0)),
    # left: A and C (−0.5, 1.5) (d_l² = 0.5, β = 108.4°, 1.58 m): A, the nearer one, sets
    # φ_l; right: E and G (−0.3, −1.2) (d_r² = 0.13, 104.0°, 1.24 m): E sets φ_r
    ([(0.5, 1.0), (-0.5, 1.5), (2.0, 0.5), (0.5, -1.0), (-0.3, -1.2)],
     math.atan2(1.0, 0.5), math.atan2(1.0, 0.5)),
])
def test_turn_limits_take_the_blocking_obstacle_nearest_the_heading(cells, left, right):
    dx, dy = np.array(cells).T
    got_left, got_right = turn_limits(dx, dy, 0.0, 1.0, 0.3)
    assert got_left == pytest.approx(left) and got_right == pytest.approx(right)
    # the order of the cells does not matter
    assert turn_limits(dx[::-1], dy[::-1], 0.0, 1.0, 0.3) == pytest.approx((left, right))
    # the same cells seen heading north (rotated by 90°) give the same spans
    assert turn_limits(-dy, dx, math.pi / 2, 1.0, 0.3) == pytest.approx((left, right))
    masked = masked_histogram(np.zeros(K, bool), 0.0, got_left, got_right)
    last_left = math.floor(math.degrees(left) / 5)          # sectors up to φ_l reachable
    assert not masked[last_left] and masked[last_left + 1]
    assert not masked[K - last_left] and masked[K - last_left - 1]


def test_turn_limits_one_side_only_and_none():
    # two cells left of the nose, both in the left circle: φ_l at the nearer-heading one;
    # the right side untouched; no cells at all: both spans π
    dx, dy = np.array([0.5, 1.0]), np.array([1.0, 1.5])
    assert turn_limits(dx, dy, 0.0, 1.0, 0.3) == pytest.approx((math.atan2(1.5, 1.0),
                                                               math.pi))
    assert turn_limits(dx, -dy, 0.0, 1.0, 0.3) == pytest.approx((math.pi,
                                                                math.atan2(1.5, 1.0)))
    assert turn_limits(np.array([]), np.array([]), 0.0, 1.0, 0.3) == (math.pi, math.pi)


# --- hysteresis (4.13) at exactly τ_low and τ_high -------------------------------------


def test_binary_histogram_exactly_at_the_thresholds_keeps_the_previous_state():
    # blocked only *above* τ_high, freed only *below* τ_low
    previous = np.array([False, True, False, True, False, True])
    primary = np.array([10.0, 10.0, 5.0, 5.0, 10.000001, 4.999999])
    got = binary_histogram(primary, 5.0, 10.0, previous)
    assert got.tolist() == [False, True, False, True, True, False]
    # τ_low = τ_high: no band, and a value exactly at it still keeps its state
    got = binary_histogram(np.array([7.0, 7.0, 7.5, 6.5]), 7.0, 7.0,
                           np.array([True, False, False, True]))
    assert got.tolist() == [True, False, True, False]
    # after a reset (no previous histogram) a value at τ_high is free
    assert not binary_histogram(np.array([10.0]), 5.0, 10.0).any()


def test_vfh_plus_hysteresis_exactly_at_the_thresholds():
    # one c = 10 cell east: 12 cells away m = 100·(257 − 144) = 11,300 (sector 0's H^p);
    # 5 cells 23,200; 15 cells 3,200. τ_low = 11,300 < τ_high = 20,000, then
    # τ_high = 11,300: the exact value never switches the sector.
    def run(tau_low, tau_high, distances):
        grid = open_grid()
        planner = make_planner("vfh-plus", Config.from_dict(
            {"planner": {"tau_low": tau_low, "tau_high": tau_high}}))
        planner.reset(np.random.default_rng(0))
        out = []
        for cells in distances:
            grid.counts[CENTRE, CENTRE + 1:] = 0
            grid.counts[CENTRE, CENTRE + cells] = 10
            d = planner.decide(observe(grid, Pose(XY, XY, 0.0), goal_at(0.0)))
            out.append((float(d.record.histograms.primary[0]),
                        bool(d.record.histograms.binary[0])))
        return out

    # at τ_low: stays blocked after 5 cells, stays free after 15 cells
    assert run(11300, 20000, [5, 12, 15, 12]) == [(23200.0, True), (11300.0, True),
                                                  (3200.0, False), (11300.0, False)]
    # at τ_high: stays free from the reset, stays blocked after 5 cells
    assert run(5000, 11300, [12, 5, 12, 15]) == [(11300.0, False), (23200.0, True),
                                                 (11300.0, True), (3200.0, False)]


def test_projected_nodes_start_their_hysteresis_from_the_parent_view(monkeypatch):
    # every node's view is built with the binary histogram of the view it was expanded
    # from (the root's for depth 1), never from all free nor from the root's below that
    calls = {}
    real = vfh_star.polar_view

    def spy(grid_, table, pose, goal, speed, config, tau, previous_binary):
        view = real(grid_, table, pose, goal, speed, config, tau, previous_binary)
        calls[(pose.x, pose.y, pose.yaw)] = (previous_binary, view)
        return view

    monkeypatch.setattr(vfh_star, "polar_view", spy)
    cfg = Config.from_dict({"planner": {"always_search": True, "n_g": 3}})
    checked_deep = differs = inherited = 0
    for seed in SEEDS:
        grid, pose, speed, goal = random_scene(seed)
        calls.clear()
        planner = make_planner("vfh-star", cfg)
        planner.reset(np.random.default_rng(0))
        d = planner.decide(observe(grid, pose, goal, speed=speed))
        if d.record.search is None:
            continue
        tree, root_binary = d.record.search.tree, d.record.histograms.binary
        for node in tree:
            if not node.expanded or node.parent < 0:
                continue
            parent = tree[node.parent]
            expected = (root_binary if parent.parent < 0
                        else calls[(parent.pose.x, parent.pose.y, parent.pose.yaw)][1].binary)
            previous_binary, view = calls[(node.pose.x, node.pose.y, node.pose.yaw)]
            assert previous_binary is not None
            np.testing.assert_array_equal(previous_binary, expected)
            if parent.parent >= 0:
                checked_deep += 1
                differs += bool(np.any(expected != root_binary))
            # sectors between the thresholds whose blocked state comes from the parent
            tau = planner.thresholds(0.2)
            band = (view.primary >= tau.low) & (view.primary <= tau.high)
            inherited += int(np.count_nonzero(band & view.binary))
    assert checked_deep > 0 and differs > 0 and inherited > 0


# --- the r_obs width of the VFH* search trigger ----------------------------------------


@pytest.mark.parametrize(("across", "blocked"), [(0.415, True), (0.425, False),
                                                 (-0.415, True), (-0.425, False)])
def test_search_trigger_corridor_is_r_obs_wide(across, blocked):
    # r_obs = 0.27 + 0.15 = 0.42 m. One c = 20 cell 1.5 m ahead (column CENTRE + 10) in
    # row CENTRE ± 3 (centre y = 6.525 m or 5.625 m); the vehicle flies east towards a
    # goal level with it, ``across`` (m) to the side of the cell's centre
    row = CENTRE + (3 if across > 0 else -3)
    cell_y = (row + 0.5) * RES
    y = cell_y - across
    grid = open_grid()
    grid.counts[row, CENTRE + 10] = 20
    cfg = Config()
    planner = make_planner("vfh-star", cfg)
    planner.reset(np.random.default_rng(0))
    pose, goal = Pose(XY, y, 0.0), (XY + 5.0, y)
    table = planner.active_window(RES)
    assert cfg.r_obs_m == pytest.approx(0.42)
    assert path_blocked(grid, table, pose, goal, cfg.r_obs_m) is blocked
    d = planner.decide(observe(grid, pose, goal))
    assert d.searched is blocked
    assert (d.record.search is not None) is blocked
