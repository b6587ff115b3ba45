"""The global layer of vfh-star-global (``planning.route``) against independent oracles,
and the planner in a dead-end room the thesis's VFH* cannot leave."""

import itertools
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from helpers import open_grid
from sonarnav.config import Config
from sonarnav.planning import check_planner, make_planner
from sonarnav.planning.base import map_config
from sonarnav.planning.records import HistogramRecord
from sonarnav.planning.route import (
    RouteConfig,
    carrot,
    clearance_field,
    cost_map,
    descend,
    grid_dijkstra,
    hysteresis_path,
    narrowest_gap_m,
    plan_route,
)
from sonarnav.planning.vfh_star_global import RouteRecord
from sonarnav.sim import run_episode
from sonarnav.sim.simulator import Simulator
from sonarnav.world import load_world

DEAD_END = Path(__file__).parent / "data" / "dead_end.yaml"
ROUTE = RouteConfig()
RADIUS = Config().vehicle.radius_m


def _scipy_dijkstra(cost, start, res):
    """The same graph built edge by edge for scipy's Dijkstra (the oracle)."""
    h, w = cost.shape
    rows, cols, weights = [], [], []
    for iy in range(h):
        for ix in range(w):
            for dy in (-1, 0, 1):
                for dx in (-1, 0, 1):
                    ny, nx = iy + dy, ix + dx
                    if (dx, dy) == (0, 0) or not (0 <= ny < h and 0 <= nx < w):
                        continue
                    if not np.isfinite(cost[ny, nx]):
                        continue
                    if dx and dy and not (np.isfinite(cost[iy, nx]) and np.isfinite(cost[ny, ix])):
                        continue
                    here = cost[iy, ix] if np.isfinite(cost[iy, ix]) else 1.0
                    length = res * (math.sqrt(2.0) if dx and dy else 1.0)
                    rows.append(iy * w + ix)
                    cols.append(ny * w + nx)
                    weights.append(length * 0.5 * (here + cost[ny, nx]))
    graph = csr_matrix((weights, (rows, cols)), shape=(h * w, h * w))
    return dijkstra(graph, indices=start[1] * w + start[0]).reshape(h, w)


@pytest.mark.parametrize("seed", range(4))
def test_grid_dijkstra_equals_scipy_on_random_costs(seed):
    rng = np.random.default_rng(seed)
    cost = rng.uniform(1.0, 5.0, (14, 17))
    cost[rng.random(cost.shape) < 0.25] = np.inf
    start = (3, 4)
    cost[start[1], start[0]] = 1.0
    expected = _scipy_dijkstra(cost, start, 0.15)
    got = grid_dijkstra(cost, *start, 0.15)
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert np.array_equal(np.isinf(got), np.isinf(expected))


def test_descend_follows_the_distance_field_down_to_its_zero():
    cost = np.ones((20, 20))
    cost[5:15, 10] = np.inf                       # a wall with gaps at both ends
    dist = grid_dijkstra(cost, 15, 10, 0.1)       # from (15, 10)
    cells = descend(dist, cost, 2, 10, 0.1)
    assert cells[0] == (2, 10) and cells[-1] == (15, 10)
    values = [dist[y, x] for x, y in cells]
    assert all(b < a for a, b in itertools.pairwise(values))
    assert all(np.isfinite(cost[y, x]) for x, y in cells)
    steps = sum(0.1 * math.hypot(b[0] - a[0], b[1] - a[1])
                for a, b in itertools.pairwise(cells))
    assert steps == pytest.approx(dist[10, 2])    # unit costs: path length = distance


def test_cost_map_blocks_within_radius_plus_half_a_cell_and_charges_the_unknown():
    grid = open_grid(40, 0.1)
    grid.counts[20, 20] = 15                      # one occupied cell
    grid.explored[:, 30:] = False                 # a band nobody has looked at
    clearance = clearance_field(grid.occupied, 0.1)
    cost = cost_map(grid, clearance, ROUTE, RADIUS)
    iy, ix = np.mgrid[0:40, 0:40]
    centre_distance = 0.1 * np.hypot(ix - 20, iy - 20)
    assert np.array_equal(~np.isfinite(cost), centre_distance <= RADIUS + 0.05)
    # far from everything: cost 1, plus unknown_cost where nothing was looked at
    assert cost[2, 2] == 1.0
    # the soft band rises towards the unexplored as towards a wall, so an unknown cell
    # costs 1 + soft_weight + unknown_cost; its free neighbour pays the band alone
    assert cost[2, 38] == pytest.approx(1.0 + ROUTE.soft_weight + ROUTE.unknown_cost)
    edge = RADIUS + 0.05 + ROUTE.soft_m - (0.1 + RADIUS + 0.05)
    assert cost[2, 29] == pytest.approx(1.0 + ROUTE.soft_weight * (edge / ROUTE.soft_m) ** 2)
    # the soft band: at distance d beyond the blocked band the closed form
    d = 0.1 * 6                                   # six cells from the occupied one
    expected = 1.0 + ROUTE.soft_weight * ((RADIUS + 0.05 + ROUTE.soft_m - d) / ROUTE.soft_m) ** 2
    assert cost[20, 26] == pytest.approx(expected)


def test_route_goes_round_a_wall_and_the_carrot_stays_in_sight():
    grid = open_grid(60, 0.1)
    grid.counts[10:50, 30] = 15                   # a wall x = 3 m, y = 1 … 5 m
    route = plan_route(grid, (1.0, 3.0), (5.0, 3.0), ROUTE, RADIUS, 0.0)
    assert route.reachable and not route.relaxed
    assert route.path[0] == pytest.approx((1.05, 3.05))
    assert route.path[-1] == pytest.approx((5.05, 3.05))
    xs, ys = route.path.T
    crossing = np.abs(xs - 3.05) < 0.06
    assert np.all((ys[crossing] < 1.0) | (ys[crossing] > 5.0))   # round an end
    sub = carrot(route, grid, (1.0, 3.0), (5.0, 3.0), ROUTE.carrot_m)
    assert sub != (5.0, 3.0)
    # in sight: the segment to the sub-goal stays left of the wall
    assert sub[0] < 3.0 - RADIUS


def test_goal_out_of_reach_heads_for_the_nearest_reachable_cell():
    grid = open_grid(60, 0.1)
    grid.counts[35:45, 35] = grid.counts[35:45, 45] = 15
    grid.counts[35, 35:46] = grid.counts[45, 35:46] = 15  # a closed box round (4, 4)
    route = plan_route(grid, (1.0, 1.0), (4.05, 4.05), ROUTE, RADIUS, 0.0)
    assert not route.reachable
    tx, ty = route.target
    # just outside the box's lower-left corner region, nearer the goal than the start
    assert math.hypot(tx - 4.05, ty - 4.05) < math.hypot(1.0 - 4.05, 1.0 - 4.05)
    assert not (3.5 <= tx <= 4.6 and 3.5 <= ty <= 4.6)


@pytest.mark.parametrize("width_cells", [6, 9, 14])
def test_gap_width_is_measured_across_the_path(width_cells):
    grid = open_grid(60, 0.1)
    grid.counts[:, 20] = 15
    grid.counts[:, 21 + width_cells] = 15         # a corridor along y
    x = 0.1 * (20.5 + (width_cells + 1) / 2)
    route = plan_route(grid, (x, 1.0), (x, 5.0), ROUTE, 0.05, 0.0)
    gap = narrowest_gap_m(route, grid, 2.0)
    # from a cell centre to the first occupied cell on each side, marched by quarters
    assert gap == pytest.approx(0.1 * (width_cells + 1), abs=0.1)
    one_wall = open_grid(60, 0.1)
    one_wall.counts[:, 20] = 15
    beside = plan_route(one_wall, (3.65, 2.0), (3.65, 4.0), ROUTE, RADIUS, 0.0)
    assert narrowest_gap_m(beside, one_wall, 2.0) == math.inf


def test_vfh_star_global_follows_the_planner_contract():
    check_planner("vfh-star-global")


def test_vfh_star_global_leaves_a_dead_end_room_the_thesis_vfh_star_cannot():
    world = load_world(DEAD_END)
    config = Config()
    outcomes = {}
    for name in ("vfh-star", "vfh-star-global"):
        episode = run_episode(world, make_planner(name, config), config,
                              np.random.default_rng(1), record=(name == "vfh-star-global"))
        outcomes[name] = episode
    ours = outcomes["vfh-star-global"]
    assert ours.stats.outcome == "reached" and ours.stats.min_clearance_m > 0.05
    assert outcomes["vfh-star"].stats.outcome != "reached"
    records = [d.decision.record for d in ours.trace.decisions]
    assert all(isinstance(r, RouteRecord) and isinstance(r, HistogramRecord) for r in records)
    assert records[0].replanned and records[0].reason == "first"
    assert all(r.subgoal is not None and r.route is not None for r in records)
    # it left through the door in the south wall (y = 4 m) before turning north
    assert min(d.pose.y for d in ours.trace.decisions) < 4.0


@pytest.mark.parametrize("name, overrides, cell, model, shadow", [
    ("vfh-star", (), 0.15, "voting", False),
    ("vfh-star-global", (), 0.075, "carving", True),
    ("vfh-star-global", ("route.map_cell_m=0.1", "route.map_model=voting",
                         "route.map_miss_shadow=false"), 0.1, "voting", False),
])
def test_the_vehicle_maps_with_the_grid_its_planner_names(name, overrides, cell, model, shadow):
    """The simulator builds the map a planner asks for (``grid_config``): the thesis's
    planners use ``config.grid``, vfh-star-global its ``route.map_*`` grid; the planner's
    own parameters (its local VFH*'s cell size) agree with the map it is given."""
    config = Config().with_overrides(overrides)
    planner = make_planner(name, config)
    simulator = Simulator(load_world(DEAD_END), planner, config)
    simulator.reset(np.random.default_rng(0))
    grid = simulator.grid
    assert grid.geometry.resolution == cell
    assert (grid.config.model, grid.config.miss_shadow) == (model, shadow)
    assert map_config(planner, config) is grid.config
    if name == "vfh-star-global":
        assert planner.local.config.grid.cell_m == cell


def test_the_hysteresis_covers_the_length_of_the_previous_path_it_is_given():
    path = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 1.0]])   # 1 m, 2 m, 3 m
    assert hysteresis_path(path, 0.0) is path                       # 0: all of it
    assert len(hysteresis_path(path, 0.1)) == 1                     # the first, always
    assert len(hysteresis_path(path, 1.5)) == 2
    assert len(hysteresis_path(path, 2.0)) == 3                     # a point at 2 m is in
    assert len(hysteresis_path(path, 50.0)) == 4
    np.testing.assert_array_equal(hysteresis_path(path, 2.5), path[:3])


def test_a_shorter_hysteresis_discounts_only_the_start_of_the_previous_path():
    """The cells near the far part of the previous path cost what they would without it."""
    grid = open_grid(60, 0.1)
    radius = 0.2
    previous = plan_route(grid, (0.5, 3.0), (5.5, 3.0), RouteConfig(), radius, 0.0)
    costs = {}
    for length in (0.0, 1.0):
        route = RouteConfig(hysteresis_m=length)
        again = plan_route(grid, (0.5, 3.0), (5.5, 3.0), route, radius, 0.1,
                           previous=previous)
        costs[length] = again.cost
    fresh = previous.cost
    near, far = (30, 10), (30, 45)          # (iy, ix): 0.5 m and 4 m along the path
    assert costs[0.0][near] == pytest.approx(0.7 * fresh[near])
    assert costs[0.0][far] == pytest.approx(0.7 * fresh[far])
    assert costs[1.0][near] == pytest.approx(0.7 * fresh[near])
    assert costs[1.0][far] == fresh[far]
