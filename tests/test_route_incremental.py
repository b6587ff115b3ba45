"""The incremental route of ``vfh-star-global`` (``planning.route_incremental``) against
its reference ``route.plan_route``: the same cost map, cost-to-go and path at every
replan of a recorded flight and over random sequences of map updates (goal out of reach,
relaxed cost map, start blocked or shut in included); its parts against brute-force
oracles — the truncated distance field against ``scipy.ndimage.distance_transform_edt``,
the change tracking against a whole-grid comparison, the lines of sight, the path
stencil and the descent against their NumPy/reference versions."""

import copy
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage

from sonarnav.config import Config, GridConfig
from sonarnav.evaluation.indoor import generate_suite
from sonarnav.geometry import GridGeometry
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.mapping.distance import FAR, TruncatedDistance, build_field
from sonarnav.mapping.free_space import FreeSpace
from sonarnav.mapping.kernels import TILE_SHIFT
from sonarnav.mapping.tracking import OCCUPIED, UNDECLARED, MapTracker, status_array
from sonarnav.planning import make_planner
from sonarnav.planning import route_kernels as rk
from sonarnav.planning.route import (
    RouteConfig,
    block_radius_m,
    clearance_field,
    clip_cell,
    descend,
    grid_dijkstra,
    line_open,
    plan_route,
    undeclared,
)
from sonarnav.planning.route_incremental import IncrementalRoute
from sonarnav.sim.simulator import Simulator
from sonarnav.types import Reading

ROUTE = RouteConfig()
RADIUS = Config().vehicle.radius_m
CARVING = GridConfig(cell_m=ROUTE.map_cell_m, model="carving", miss_shadow=True)


# ---------------------------------------------------------------- the oracle comparison

def _settled(search, engine) -> np.ndarray:
    """The cells whose cost-to-go D* Lite guarantees: consistent (g = rhs, finite) with a
    key no greater than the least key still queued (every cell when the queue is empty;
    LPA*'s invariant, Koenig & Likhachev 2002)."""
    g, rhs = search.g, search.rhs
    size = int(search.meta[rk.SIZE])
    ok = np.isfinite(g) & (g == rhs)
    if size == 0:
        return ok
    w = engine.width
    cells = np.arange(engine.n)
    target = int(search.meta[rk.TARGET])
    dx = np.abs(cells % w - target % w)
    dy = np.abs(cells // w - target // w)
    octile = search.fmeta[rk.HSCALE] * (np.maximum(dx, dy) + (math.sqrt(2.0) - 1.0)
                                        * np.minimum(dx, dy))
    k1 = g + octile + search.fmeta[rk.KM]
    top1, top2 = search.keys[0]
    return ok & ((k1 < top1) | ((k1 == top1) & (g <= top2)))


def assert_same_route(engine, route, ref, grid, start_xy, goal) -> str:
    """``route`` (the engine's) is ``ref`` (``plan_route``'s): cost map, path, target and
    flags exactly, cost-to-go within 1e-9 wherever the engine knows it. Returns which
    case the plan was ("reached", "entered", "relaxed", "out of reach", "shut in")."""
    assert route.reachable == ref.reachable
    assert route.relaxed == ref.relaxed
    assert route.target == ref.target
    assert np.array_equal(route.cost, ref.cost)             # inf where inf, bit for bit
    assert np.array_equal(route.path, ref.path)
    g = grid.geometry
    sx, sy = clip_cell(g, *start_xy)
    gx, gy = clip_cell(g, *goal)
    if ref.reachable:
        reference = grid_dijkstra(ref.cost, gx, gy, g.resolution).reshape(-1)
        search = engine.searches[ref.relaxed]
        known = _settled(search, engine)
        value = search.g.copy()
        goal_cell = gy * g.width + gx                       # 0 by definition (even if the
        known[goal_cell], value[goal_cell] = True, 0.0      # plan never expanded it)
        ix, iy = g.world_to_cell(route.path[:, 0], route.path[:, 1])
        on_path = np.atleast_1d(iy) * g.width + np.atleast_1d(ix)
        assert known[on_path].all()                         # the path's are all known
        np.testing.assert_allclose(value[known], reference[known], rtol=0, atol=1e-9)
        assert np.isfinite(reference[known]).all()
        if ref.relaxed:
            return "relaxed"
        return "reached" if np.isfinite(reference[sy * g.width + sx]) else "entered"
    if len(ref.path) == 1 and ref.relaxed:
        return "shut in"
    reference = grid_dijkstra(ref.cost, sx, sy, g.resolution).reshape(-1)
    ix, iy = g.world_to_cell(route.path[:, 0], route.path[:, 1])
    on_path = np.atleast_1d(iy) * g.width + np.atleast_1d(ix)
    np.testing.assert_allclose(engine._dist[on_path], reference[on_path], rtol=0, atol=1e-9)
    return "out of reach"


class Checked:
    """Wraps an engine's ``plan``: every plan compared with ``plan_route`` on the same grid,
    start, goal, previous route and visits; the cases met are counted."""

    def __init__(self, engine: IncrementalRoute) -> None:
        self.engine, self.plan = engine, engine.plan
        self.previous = None
        self.cases: dict[str, int] = {}

    def __call__(self, grid, start_xy, goal, t_s, yaw=0.0):
        visits = None if self.engine.visits is None else self.engine.visits.copy()
        before = None if self.previous is None else self.previous.cost.copy()
        route = self.plan(grid, start_xy, goal, t_s, yaw)
        if before is not None:                              # a published route never changes
            assert np.array_equal(self.previous.cost, before)
        ref = plan_route(grid, start_xy, goal, self.engine.route, self.engine.radius_m, t_s,
                         previous=self.previous, visits=visits)
        case = assert_same_route(self.engine, route, ref, grid, start_xy, goal)
        self.cases[case] = self.cases.get(case, 0) + 1
        self.previous = route
        return route


# ---------------------------------------------------------------- a recorded flight

def _office():
    item = next(generate_suite(["office"], 0, 1, Config(), tasks_per_world=2))
    return item.world, item.tasks


@pytest.mark.parametrize("task_index", [0, 1])
def test_every_replan_of_an_office_flight_is_plan_routes(task_index):
    world, tasks = _office()
    task = tasks[task_index]
    config = Config().with_overrides(["sim.time_limit_s=25"])
    planner = make_planner("vfh-star-global", config)
    checked = Checked(planner.engine)
    planner.engine.plan = checked
    sim = Simulator(world, planner, config)
    sim.reset(np.random.default_rng(3), task.start, task.goal)
    while sim.step() is None:
        pass
    stats = planner.engine.stats
    assert stats["plans"] == sum(checked.cases.values()) >= 20
    assert stats["builds"] == 1                   # every later plan was a repair


def test_a_flight_flies_as_with_plan_route():
    """The same flight, decision by decision, with the engine and with ``plan_route``
    itself in its place (the planner before the incremental layer)."""
    world, tasks = _office()
    task = tasks[0]
    config = Config().with_overrides(["sim.time_limit_s=12"])

    def fly(reference: bool):
        planner = make_planner("vfh-star-global", config)
        if reference:
            engine = planner.engine
            previous = {}

            def plan(grid, start_xy, goal, t_s, yaw=0.0):
                route = plan_route(grid, start_xy, goal, ROUTE, RADIUS, t_s,
                                   previous=previous.get("route"), visits=engine.visits)
                previous["route"] = route
                return route
            engine.plan = plan
        sim = Simulator(world, planner, config)
        sim.reset(np.random.default_rng(5), task.start, task.goal)
        poses = []
        while sim.step() is None:
            poses.append((sim.state.x, sim.state.y, sim.state.yaw))
        return np.array(poses), sim.grid.counts.copy()

    poses, counts = fly(False)
    ref_poses, ref_counts = fly(True)
    assert np.array_equal(poses, ref_poses)
    assert np.array_equal(counts, ref_counts)


# ---------------------------------------------------------------- random map sequences

def _random_grid(rng, width: int, height: int, res: float) -> CertaintyGrid:
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, res, width, height), CARVING)
    grid.explored[:] = rng.random(grid.explored.shape) < 0.8
    grid.counts[:] = np.where(grid.explored, 0, grid.config.initial)
    return grid


def _walls(rng, grid, n: int) -> None:
    """Draw ``n`` random wall segments (occupied, explored, echoed) and a few random
    cells; the caller ``touch``es."""
    h, w = grid.counts.shape
    for _ in range(n):
        x0, y0 = int(rng.integers(w)), int(rng.integers(h))
        length = int(rng.integers(2, max(3, w // 2)))
        if rng.random() < 0.5:
            sl = (slice(y0, y0 + 1), slice(x0, x0 + length))
        else:
            sl = (slice(y0, y0 + length), slice(x0, x0 + 1))
        grid.counts[sl] = grid.config.c_max
        grid.explored[sl] = True
        grid.echoed[sl] = True


def _edit(rng, grid) -> None:
    """One random change of the map: readings from random poses (the kernels' stamps),
    or cells written directly (then ``touch``)."""
    h, w = grid.counts.shape
    res = grid.geometry.resolution
    kind = rng.integers(4)
    if kind == 0:
        for _ in range(int(rng.integers(1, 8))):
            r = math.nan if rng.random() < 0.3 else float(rng.uniform(0.2, 3.0))
            grid.update(Reading(0.0, "pan", float(rng.uniform(0, w * res)),
                                float(rng.uniform(0, h * res)),
                                float(rng.uniform(-math.pi, math.pi)), r))
    elif kind == 1:
        _walls(rng, grid, int(rng.integers(1, 3)))
        grid.touch()
    elif kind == 2:                                   # clear a patch
        x0, y0 = int(rng.integers(w)), int(rng.integers(h))
        sl = (slice(y0, y0 + int(rng.integers(1, 6))), slice(x0, x0 + int(rng.integers(1, 6))))
        grid.counts[sl] = 0
        grid.explored[sl] = True
        grid.echoed[sl] = False
        grid.touch()
    else:                                             # forget a patch (undeclared again)
        x0, y0 = int(rng.integers(w)), int(rng.integers(h))
        sl = (slice(y0, y0 + int(rng.integers(1, 5))), slice(x0, x0 + int(rng.integers(1, 5))))
        grid.explored[sl] = False
        grid.touch()


def _run_sequence(seed: int, steps: int = 12, *, width=None, height=None, res=None,
                  density=None) -> dict[str, int]:
    rng = np.random.default_rng(seed)
    width = width or int(rng.integers(8, 48))
    height = height or int(rng.integers(8, 48))
    res = res or float(rng.choice([0.075, 0.1, 0.15, 0.25]))
    grid = _random_grid(rng, width, height, res)
    _walls(rng, grid, density if density is not None else int(rng.integers(0, 12)))
    route = RouteConfig(hysteresis=float(rng.choice([0.7, 1.0, 0.4])),
                        visit_cost=float(rng.choice([0.2, 0.0, 1.5])),
                        hysteresis_m=(0.0, 0.5, 2.0)[seed % 3])   # no draw: same sequences
    engine = IncrementalRoute(route, RADIUS)
    checked = Checked(engine)
    goal = (float(rng.uniform(0, width * res)), float(rng.uniform(0, height * res)))
    xy = (float(rng.uniform(0, width * res)), float(rng.uniform(0, height * res)))
    for step in range(steps):
        for _ in range(int(rng.integers(0, 4))):
            engine.visit(grid, *xy)
        route_now = checked(grid, xy, goal, 0.1 * step)
        if rng.random() < 0.7 and len(route_now.path) > 1:   # fly some way along it
            k = int(rng.integers(1, min(len(route_now.path), 6)))
            xy = tuple(float(v) for v in route_now.path[k])
        elif rng.random() < 0.3:
            xy = (float(rng.uniform(0, width * res)), float(rng.uniform(0, height * res)))
        if rng.random() < 0.1:                            # a new goal: built afresh
            goal = (float(rng.uniform(0, width * res)), float(rng.uniform(0, height * res)))
        _edit(rng, grid)
    # the whole cost-to-go field, once every cell is made consistent
    for relax, search in engine.searches.items():
        search.catch_up(engine, int(search.meta[rk.TARGET]))
        search.towards(engine, int(search.meta[rk.TARGET]), until_empty=True)
        g = grid.geometry
        gx, gy = clip_cell(g, *goal)
        if engine.goal_cell != gy * g.width + gx:
            continue
        reference = grid_dijkstra(search.cost.reshape(g.shape), gx, gy, g.resolution)
        reference = reference.reshape(-1)
        assert np.array_equal(np.isinf(search.g), np.isinf(reference)), relax
        finite = np.isfinite(reference)
        np.testing.assert_allclose(search.g[finite], reference[finite], rtol=0, atol=1e-9)
    return checked.cases


def test_seeded_random_sequences_match_plan_route_and_meet_every_case():
    cases: dict[str, int] = {}
    for seed in range(40):
        for case, n in _run_sequence(seed).items():
            cases[case] = cases.get(case, 0) + n
    assert set(cases) == {"reached", "entered", "relaxed", "out of reach", "shut in"}, cases


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1))
def test_random_sequences_match_plan_route(seed):
    _run_sequence(seed, steps=8)


def _box_grid(gap_cells: int, res: float = 0.075, n: int = 40) -> CertaintyGrid:
    """An explored, free grid with a closed box round its centre, a door of
    ``gap_cells`` cells in its left wall (0: none)."""
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, res, n, n), CARVING)
    grid.counts[:] = 0
    grid.explored[:] = True
    lo, hi = n // 2 - 8, n // 2 + 8
    for sl in ((slice(lo, hi + 1), lo), (slice(lo, hi + 1), hi), (lo, slice(lo, hi + 1)),
               (hi, slice(lo, hi + 1))):
        grid.counts[sl] = grid.config.c_max
        grid.echoed[sl] = True
    if gap_cells:
        mid = n // 2
        grid.counts[mid - gap_cells // 2:mid - gap_cells // 2 + gap_cells, lo] = 0
        grid.echoed[mid - gap_cells // 2:mid - gap_cells // 2 + gap_cells, lo] = False
    grid.touch()
    return grid


def _shut_in(grid) -> None:
    """Fill the box's inside but the cell at its centre: no step leads out of it."""
    grid.counts[13:28, 13:28] = grid.config.c_max
    grid.counts[20, 20] = 0
    grid.touch()


@pytest.mark.parametrize(("gap", "start", "goal", "case"), [
    (0, (0.3, 0.3), (1.5, 1.5), "out of reach"),       # the goal boxed in
    (8, (0.3, 1.5), (1.5, 1.5), "relaxed"),            # a door only the radius passes
    (20, (0.3, 1.5), (1.5, 1.5), "reached"),           # a wide door
    (0, (1.54, 1.54), (0.3, 0.3), "shut in"),          # nowhere to go from the start
])
def test_the_cases_of_plan_route(gap, start, goal, case):
    grid = _box_grid(gap)
    if case == "shut in":
        _shut_in(grid)
    engine = IncrementalRoute(ROUTE, RADIUS)
    checked = Checked(engine)
    checked(grid, start, goal, 0.0)
    engine.visit(grid, *start)
    checked(grid, start, goal, 1.0)       # again, repaired with nothing but a visit changed
    assert checked.cases == {case: 2}
    assert engine.stats["builds"] == 1


def test_a_start_in_the_blocked_band_enters_the_route_from_the_nearest_open_cell():
    grid = _box_grid(20)
    grid.counts[5, 5:30] = grid.config.c_max          # a wall just mapped beside the start
    grid.touch()
    engine = IncrementalRoute(ROUTE, RADIUS)
    checked = Checked(engine)
    start = (0.5 * 0.075 + 10 * 0.075, 7.5 * 0.075)   # two cells off the wall: blocked
    checked(grid, start, (1.5, 1.5), 0.0)
    assert checked.cases == {"entered": 1}


def test_a_grid_of_another_lineage_or_goal_is_planned_afresh():
    grid = _box_grid(20)
    engine = IncrementalRoute(ROUTE, RADIUS)
    checked = Checked(engine)
    checked(grid, (0.3, 1.5), (1.5, 1.5), 0.0)
    later = copy.deepcopy(grid)                        # a copy: the same lineage
    later.update(Reading(0.0, "pan", 0.3, 1.5, 0.0, 0.8))
    checked(later, (0.3, 1.5), (1.5, 1.5), 0.5)
    assert engine.stats["builds"] == 1
    other = _box_grid(8)                               # another grid: another lineage
    checked(other, (0.3, 1.5), (1.5, 1.5), 1.0)
    checked(other, (0.3, 1.5), (1.6, 1.5), 1.5)        # another goal cell
    assert engine.stats["builds"] == 3
    assert grid.lineage != other.lineage == copy.deepcopy(other).lineage


# ---------------------------------------------------------------- distance fields

def _edt_d2(features: np.ndarray) -> np.ndarray:
    """Squared distance (cells²) to the nearest feature cell by brute force over scipy's
    exact transform (inf without features)."""
    if not features.any():
        return np.full(features.shape, np.inf)
    return np.rint(ndimage.distance_transform_edt(~features) ** 2)


def _truncated(d2: np.ndarray, reach: int) -> np.ndarray:
    return np.where(d2 <= reach * reach, d2, FAR).astype(np.int64)


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 40), st.integers(1, 40), st.floats(0.0, 0.3), st.integers(1, 14),
       st.integers(0, 2**32 - 1))
def test_truncated_distance_is_scipys_within_reach(h, w, density, reach, seed):
    rng = np.random.default_rng(seed)
    status = (rng.random((h, w)) < density).astype(np.uint8) * OCCUPIED
    out = np.empty((h, w), dtype=np.int32)
    build_field(status, OCCUPIED, OCCUPIED, reach, out)
    assert np.array_equal(out, _truncated(_edt_d2(status == OCCUPIED), reach))


@pytest.mark.parametrize("method", ["flips", "windows", "auto"])
@settings(max_examples=40, deadline=None)
@given(st.integers(4, 70), st.integers(4, 70), st.integers(1, 15), st.integers(0, 2**32 - 1))
def test_truncated_distance_updates_are_a_rebuild(method, h, w, reach, seed):
    """Flips of two status bits, features = undeclared and not occupied (the route's
    second field): after each batch the field equals a rebuild and scipy's, and exactly
    the cells whose value changed are reported, cell by cell or window by window."""
    rng = np.random.default_rng(seed)
    status = rng.integers(0, 4, (h, w)).astype(np.uint8)
    bits, want = OCCUPIED | UNDECLARED, UNDECLARED
    field = TruncatedDistance(status, bits, want, reach)
    mark = np.zeros(h * w, dtype=np.int32)
    changed = np.empty(h * w, dtype=np.int32)
    for stamp in range(1, 6):
        before_field = field.field.copy()
        if stamp % 2:                                 # anywhere
            flips = rng.choice(h * w, size=int(rng.integers(1, max(2, h * w // 6))),
                               replace=False)
        else:                                         # in one small patch
            y, x = int(rng.integers(0, h)), int(rng.integers(0, w))
            patch = np.arange(h * w).reshape(h, w)[y:y + 5, x:x + 5].reshape(-1)
            flips = rng.choice(patch, size=int(rng.integers(1, patch.size + 1)),
                               replace=False)
        flat = status.reshape(-1)
        before = flat[flips].copy()
        flat[flips] = rng.integers(0, 4, flips.size).astype(np.uint8)
        real = flat[flips] != before                  # a tracker reports flips only
        n = field.apply(status, flips[real].astype(np.int32), before[real], mark, stamp,
                        changed, 0, method=method)
        expected = _truncated(_edt_d2((status & bits) == want), reach)
        assert np.array_equal(field.field, expected)
        rebuilt = np.empty((h, w), dtype=np.int32)
        build_field(status, bits, want, reach, rebuilt)
        assert np.array_equal(field.field, rebuilt)
        moved = set(np.flatnonzero(field.field != before_field).tolist())
        assert sorted(changed[:n].tolist()) == sorted(moved)


@pytest.mark.parametrize("seed", range(6))
def test_the_free_space_layer_is_the_brute_force_one_after_every_change(seed):
    # blocked = an occupied centre within the blocking radius (scipy's transform of the
    # whole grid), undeclared = route.undeclared; every cell whose blocked or undeclared
    # state flipped is among the cells sync reports
    rng = np.random.default_rng(seed)
    res = ROUTE.map_cell_m
    grid = _random_grid(rng, int(rng.integers(10, 40)), int(rng.integers(10, 40)), res)
    _walls(rng, grid, 4)
    grid.touch()
    block = block_radius_m(RADIUS, res)
    reach = math.ceil(block / res) + 1
    space = FreeSpace(grid, reach, 3)
    n_cells = grid.counts.size
    mark, changed = np.zeros(n_cells, dtype=np.int32), np.empty(n_cells, dtype=np.int32)
    before = (space.blocked(block), space.undeclared())
    for step in range(1, 15):
        _edit(rng, grid)
        assert space.follows(grid)
        n, _ = space.sync(grid, mark, step, changed, 0)
        clearance = clearance_field(grid.counts >= grid.config.threshold, res)
        for radius in (2 * res, 3 * res):           # on cell distances: <= matters
            assert np.array_equal(space.blocked(radius), clearance <= radius)
        now = (space.blocked(block), space.undeclared())
        assert np.array_equal(now[0], clearance <= block)
        assert np.array_equal(now[1], undeclared(grid))
        flipped = np.flatnonzero((now[0] != before[0]) | (now[1] != before[1]))
        assert set(flipped) <= set(changed[:n].tolist())
        assert len(set(changed[:n].tolist())) == n          # each once
        before = now
    with pytest.raises(ValueError, match="exceeds the field's reach"):
        space.blocked((reach + 1) * res)


def test_distance_in_metres_is_scipys_times_the_cell():
    rng = np.random.default_rng(2)
    status = (rng.random((30, 25)) < 0.05).astype(np.uint8)
    field = TruncatedDistance(status, OCCUPIED, OCCUPIED, 6)
    edt = ndimage.distance_transform_edt(status == 0) * 0.075
    near = edt <= 6 * 0.075
    got = field.distance_m(0.075)
    assert np.array_equal(got[near], edt[near])
    assert np.all(np.isinf(got[~near]))


# ---------------------------------------------------------------- change tracking

@pytest.mark.parametrize("model", ["voting", "carving"])
@pytest.mark.parametrize("reference", [False, True])
def test_tracking_reports_exactly_the_cells_whose_status_flipped(model, reference):
    rng = np.random.default_rng(11)
    config = GridConfig(cell_m=0.075, model=model, miss_shadow=True)
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 0.075, 70, 50), config)
    tracker = MapTracker(grid)
    assert tracker.follows(grid)
    seen = status_array(grid)
    for k in range(60):
        counts, explored, echoed = grid.counts.copy(), grid.explored.copy(), grid.echoed.copy()
        stamps = grid.tile_stamps.copy()
        r = math.nan if rng.random() < 0.3 else float(rng.uniform(0.2, 3.0))
        reading = Reading(0.0, "pan", float(rng.uniform(0, 5.25)), float(rng.uniform(0, 3.75)),
                          float(rng.uniform(-math.pi, math.pi)), r)
        (grid.update_reference if reference else grid.update)(reading)
        assert grid.update_count == k + 1
        # every changed cell lies in a tile stamped by this reading
        moved = (grid.counts != counts) | (grid.explored != explored) | (grid.echoed != echoed)
        iy, ix = np.nonzero(moved)
        assert np.all(grid.tile_stamps[iy >> TILE_SHIFT, ix >> TILE_SHIFT] == k + 1)
        assert np.all((grid.tile_stamps == stamps) | (grid.tile_stamps == k + 1))
        if k % 3 == 2:                    # the tracker looks now and then
            continue
        now = status_array(grid)
        cells, old = tracker.sync(grid)
        assert np.array_equal(tracker.status, now)
        expected = np.flatnonzero(now.reshape(-1) != seen.reshape(-1))
        order = np.argsort(cells)
        assert np.array_equal(cells[order], expected)
        assert np.array_equal(old[order], seen.reshape(-1)[expected])
        seen = now
    assert np.array_equal(status_array(grid) & UNDECLARED,
                          undeclared(grid).astype(np.uint8) * UNDECLARED)


def test_a_touch_after_direct_writes_is_seen_and_copies_follow():
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 0.075, 60, 60), CARVING)
    tracker = MapTracker(grid)
    grid.counts[3, 3] = grid.config.c_max                # written directly: not seen
    cells, _ = tracker.sync(grid)
    assert len(cells) == 0
    grid.counts[4, 3] = grid.config.c_max
    grid.touch()                                         # now both are
    cells, before = tracker.sync(grid)
    assert sorted(cells.tolist()) == [3 * 60 + 3, 4 * 60 + 3]
    assert np.all(before == UNDECLARED)
    later = copy.deepcopy(grid)
    later.update(Reading(0.0, "pan", 2.0, 2.0, 0.0, 1.0))
    assert tracker.follows(grid) and tracker.follows(later)
    assert not tracker.follows(CertaintyGrid(GridGeometry(0.0, 0.0, 0.075, 60, 60), CARVING))


# ---------------------------------------------------------------- the smaller kernels

@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_lines_of_sight_are_line_open_over_the_masks(seed):
    rng = np.random.default_rng(seed)
    grid = _random_grid(rng, 30, 24, 0.1)
    _walls(rng, grid, 4)
    grid.echoed[:] |= rng.random(grid.echoed.shape) < 0.1
    cost = np.where(rng.random(grid.counts.shape) < 0.05, np.inf, 1.0)
    occupied = grid.counts >= grid.config.threshold
    offsets = np.array([(dx, dy) for dy in range(-2, 3) for dx in range(-2, 3)
                        if dx * dx + dy * dy <= 5], dtype=np.int64)
    inflated = ndimage.binary_dilation(
        occupied, structure=np.array([[dx * dx + dy * dy <= 5 for dx in range(-2, 3)]
                                      for dy in range(-2, 3)]))
    masks = {rk.LINE_ROUTE: ~np.isfinite(cost) | undeclared(grid),
             rk.LINE_OCCUPIED: ~np.isfinite(cost) | occupied,
             rk.LINE_INFLATED: inflated}
    g = grid.geometry
    for _ in range(20):
        x0, y0, x1, y1 = (float(v) for v in rng.uniform(-0.2, 3.2, 4))
        for mode, mask in masks.items():
            got = rk.line_clear(mode, x0, y0, x1, y1, cost.reshape(-1), grid.counts,
                                grid.explored, grid.echoed, grid.config.threshold,
                                max(grid.config.initial, 1), offsets, g.origin_x, g.origin_y,
                                g.resolution)
            assert got == line_open(mask, x0, y0, x1, y1, g.origin_x, g.origin_y,
                                    g.resolution), mode


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_the_path_stencil_is_two_dilations_with_the_cross(seed):
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(3, 30)), int(rng.integers(3, 30))
    previous = np.zeros(h * w, dtype=np.uint8)
    old = np.empty(0, dtype=np.int32)
    for _ in range(4):
        path = rng.choice(h * w, size=int(rng.integers(0, 12))).astype(np.int32)
        before = previous.copy()
        new = np.empty(h * w, dtype=np.int32)
        changed = np.empty(2 * h * w, dtype=np.int32)
        n_new, n_changed = rk.restencil(previous, old, path, w, h, new, changed, 0)
        mask = np.zeros(h * w, dtype=bool)
        mask[path] = True
        expected = ndimage.binary_dilation(mask.reshape(h, w), iterations=2).reshape(-1)
        assert np.array_equal(previous.astype(bool), expected)
        assert sorted(changed[:n_changed].tolist()) == \
            np.flatnonzero(before.astype(bool) != expected).tolist()
        old = new[:n_new].copy()


@pytest.mark.parametrize("seed", range(6))
def test_descend_cells_is_descend(seed):
    rng = np.random.default_rng(seed)
    cost = rng.uniform(1.0, 4.0, (25, 31))
    cost[rng.random(cost.shape) < 0.2] = np.inf
    dist = grid_dijkstra(cost, 3, 4, 0.075)
    out = np.empty(cost.size, dtype=np.int32)
    for iy, ix in zip(*np.nonzero(np.isfinite(dist)), strict=True):
        n = rk.descend_cells(dist, cost, int(ix), int(iy), 0.075, out)
        assert [(int(c % 31), int(c // 31)) for c in out[:n]] == \
            descend(dist, cost, int(ix), int(iy), 0.075)
