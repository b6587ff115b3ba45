"""The compiled kernels against the formula-by-formula references they replace: the same
bits, on recorded flight states and on random ones.

Every fast path is compared with ``==`` (no tolerance): clearance, the swept-disc test,
the nearest echo, the certainty vote, the VFH+ polar view and its candidates, the
vehicle's step, the task sampler's goal choice, and whole VFH* decisions (search trees
and chosen directions) with every polar view computed by the reference instead.
"""

import copy
import dataclasses
import math

import numpy as np
import pytest

from helpers import observe
from sonarnav.config import Config, SonarConfig
from sonarnav.evaluation.bench_corpus import build_corpus, posts_world
from sonarnav.evaluation.tasks import goal_choices
from sonarnav.geometry import (
    GridGeometry,
    Pose,
    angle_diff,
    sector_angle,
    sector_delta,
    sector_width,
    wrap_angle,
)
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.planning import make_planner, vfh_plus, vfh_star
from sonarnav.planning.clearance import window_free_distance, window_free_distance_reference
from sonarnav.planning.histogram import ActiveWindow, candidate_directions, thresholds
from sonarnav.planning.kernels import candidate_sectors
from sonarnav.sensing.sonar import Beam, nearest_echo, nearest_echo_reference
from sonarnav.types import Command, Reading, VehicleState
from sonarnav.vehicle.quadrotor import step_planar, step_planar_reference
from sonarnav.world import load_world
from sonarnav.world.surface import Buckets

CONFIG = Config()
WORLDS = ("fig3-1", "course-a", "course-c", "three-walls")


@pytest.fixture(scope="module")
def corpus():
    """Decision states recorded from VFH* flights on courses A–D and a field of posts."""
    return build_corpus(CONFIG, seconds=20.0, per_world=60)


@pytest.fixture(scope="module", params=WORLDS)
def world(request):
    return load_world(request.param)


def random_points(world, n, rng, margin=0.5):
    x0, y0, x1, y1 = world.bounds
    return rng.uniform(x0 - margin, x1 + margin, n), rng.uniform(y0 - margin, y1 + margin, n)


# ------------------------------------------------------------------ spatial index

def test_buckets_hold_every_point_once_and_bound_the_nearest_distance():
    rng = np.random.default_rng(3)
    points = np.column_stack([rng.uniform(-4, 9, 400), rng.uniform(2, 5, 400)])
    b = Buckets.of(points, size=0.7)
    stored = np.column_stack([b.xs, b.ys])
    assert sorted(map(tuple, stored)) == sorted(map(tuple, points))
    for by in range(b.ny):
        for bx in range(b.nx):
            k = by * b.nx + bx
            inside = stored[b.start[k]:b.start[k + 1]]
            assert np.all(np.floor((inside[:, 0] - b.x0) / b.size) == bx)
            assert np.all(np.floor((inside[:, 1] - b.y0) / b.size) == by)
    # brute force: from anywhere in a bucket the nearest point is within its bound
    for _ in range(300):
        bx, by = rng.integers(b.nx), rng.integers(b.ny)
        q = np.array([b.x0 + (bx + rng.random()) * b.size, b.y0 + (by + rng.random()) * b.size])
        assert np.min(np.hypot(*(points - q).T)) <= b.bound[by, bx]


# ------------------------------------------------------------------ truth world

def test_clearance_kernel_equals_the_reference(world):
    rng = np.random.default_rng(0)
    xs, ys = random_points(world, 3000, rng)
    reference = world.clearance_reference(xs, ys)
    assert np.array_equal(world.clearance(xs, ys), reference)
    scalar = np.array([world.clearance(float(x), float(y)) for x, y in zip(xs, ys, strict=True)])
    assert np.array_equal(scalar, reference)
    assert (reference == 0).any() and (reference > 1).any()   # both cases were met


def test_capped_clearance_is_exact_below_the_cap(world):
    rng = np.random.default_rng(1)
    xs, ys = random_points(world, 2000, rng)
    reference = world.clearance_reference(xs, ys)
    for cap in (0.3, 1.0, 2.5):
        assert np.array_equal(world.clearance_below(xs, ys, cap), np.minimum(reference, cap))


def test_swept_disc_kernel_equals_the_reference(world):
    rng = np.random.default_rng(2)
    xs, ys = random_points(world, 1500, rng)
    angles = rng.uniform(-math.pi, math.pi, xs.size)
    lengths = rng.choice([0.0, 0.015, 0.2, 1.5], xs.size)
    radii = rng.choice([0.0, 0.27, 0.6], xs.size)
    hits = 0
    for x, y, a, length, r in zip(xs, ys, angles, lengths, radii, strict=True):
        p0 = (float(x), float(y))
        p1 = (float(x + length * math.cos(a)), float(y + length * math.sin(a)))
        fast = world.collides(p0, p1, float(r))
        assert fast == world.collides_reference(p0, p1, float(r)), (p0, p1, r)
        hits += fast
    assert 0 < hits < xs.size


# ------------------------------------------------------------------ sensing and mapping

def test_nearest_echo_kernel_equals_the_reference(world):
    beam = Beam.from_config(SonarConfig())
    rng = np.random.default_rng(4)
    xs, ys = random_points(world, 1500, rng, margin=0.0)
    headings = rng.uniform(-4, 4, xs.size)
    echoes = [nearest_echo(world.surface, float(x), float(y), float(h), beam)
              for x, y, h in zip(xs, ys, headings, strict=True)]
    expected = [nearest_echo_reference(world.surface, float(x), float(y), float(h), beam)
                for x, y, h in zip(xs, ys, headings, strict=True)]
    assert echoes == expected
    finite = [e for e in echoes if 0 < e < math.inf]
    assert finite and math.inf in echoes


def test_nearest_echo_kernel_on_bare_points():
    """Points as obstacles (squares of side 0), as a ``map_quality`` oracle uses them."""
    beam = Beam.from_config(SonarConfig())
    rng = np.random.default_rng(5)
    points = rng.uniform(0, 8, (300, 2))
    for _ in range(500):
        x, y, h = rng.uniform(0, 8), rng.uniform(0, 8), rng.uniform(-4, 4)
        assert nearest_echo(points, x, y, h, beam) == nearest_echo_reference(points, x, y, h,
                                                                             beam)


@pytest.mark.parametrize("overrides, n", [((), 3000),
                                          (("grid.miss_shadow=true",), 600),
                                          (("grid.miss_shadow=true", "grid.model=carving"), 300)])
def test_certainty_vote_kernel_equals_the_reference(overrides, n):
    world = load_world("course-c")
    config = CONFIG.with_overrides(overrides)
    fast = CertaintyGrid.for_world(world, config)
    slow = CertaintyGrid.for_world(world, config)
    rng = np.random.default_rng(6)
    x0, y0, x1, y1 = world.bounds
    for _ in range(n):
        r = math.nan if rng.random() < 0.2 else float(rng.uniform(0.0, 6.5))
        reading = Reading(0.0, "pan", float(rng.uniform(x0 - 1, x1 + 1)),
                          float(rng.uniform(y0 - 1, y1 + 1)), float(rng.uniform(-4, 4)), r)
        fast.update(reading)
        slow.update_reference(reading)
    assert np.array_equal(fast.counts, slow.counts)
    assert np.array_equal(fast.explored, slow.explored)
    assert np.array_equal(fast.echoed, slow.echoed)
    assert len(np.unique(fast.counts)) > 5   # the votes went both ways and clamped


# ------------------------------------------------------------------ planning

def _views_equal(a, b) -> None:
    assert np.array_equal(a.magnitudes, b.magnitudes)
    assert np.array_equal(a.primary, b.primary)
    assert np.array_equal(a.binary, b.binary)
    assert np.array_equal(a.masked, b.masked)
    assert (a.left_span, a.right_span, a.turn_radius) == (b.left_span, b.right_span,
                                                          b.turn_radius)
    assert a.target_sector == b.target_sector
    assert a.candidates == b.candidates


def random_states(n, seed):
    """Random certainty grids (0.1 m cells, random density of mapped cells), poses, goals,
    speeds and hysteresis states."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        grid = CertaintyGrid(GridGeometry(0.0, 0.0, 0.1, 90, 90))
        density = rng.uniform(0.0, 0.3)
        counts = rng.integers(0, 21, grid.counts.shape)
        grid.counts[:] = np.where(rng.random(grid.counts.shape) < density, counts, 0)
        pose = Pose(float(rng.uniform(-1, 10)), float(rng.uniform(-1, 10)),
                    float(rng.uniform(-math.pi, math.pi)))
        goal = (float(rng.uniform(0, 9)), float(rng.uniform(0, 9)))
        previous = rng.random(CONFIG.planner.n_sectors) < 0.3 if rng.random() < 0.5 else None
        yield grid, pose, goal, float(rng.uniform(0, 1.6)), previous


def recorded_states(corpus):
    for s in corpus.states:
        yield s.grid, s.state.pose, s.goal, s.state.speed, None


def _compare_views(states) -> int:
    table = ActiveWindow.build(CONFIG.planner.window_cells, CONFIG.planner.n_sectors, 0.1,
                               CONFIG.r_obs_m)
    tau = thresholds(CONFIG, CONFIG.sim.planner_period_s)
    count = 0
    for grid, pose, goal, speed, previous in states:
        args = (grid, table, pose, goal, speed, CONFIG, tau, previous)
        _views_equal(vfh_plus.polar_view(*args), vfh_plus.polar_view_reference(*args))
        count += 1
    return count


def test_polar_view_kernel_equals_the_reference_on_recorded_states(corpus):
    assert _compare_views(recorded_states(corpus)) >= 250


def test_polar_view_kernel_equals_the_reference_on_random_states():
    assert _compare_views(random_states(800, seed=7)) == 800


def test_candidate_kernel_equals_the_reference():
    rng = np.random.default_rng(8)
    for _ in range(5000):
        n = int(rng.choice([8, 36, 72]))
        free = rng.random(n) < rng.uniform(0, 1)
        target = float(rng.uniform(-3, n + 3))
        s_max = int(rng.integers(1, n + 2))
        assert candidate_sectors(free, target, s_max).tolist() == \
            candidate_directions(free, target, s_max)


def use_references(monkeypatch) -> None:
    """Every polar view and every search node's children from the NumPy / Python
    references instead of the compiled kernels."""
    monkeypatch.setattr(vfh_plus, "polar_view", vfh_plus.polar_view_reference)
    monkeypatch.setattr(vfh_star, "polar_view", vfh_plus.polar_view_reference)
    monkeypatch.setattr(vfh_star, "_children", vfh_star._children_reference)


def _decisions(planner, observations):
    planner.reset(np.random.default_rng(0))
    return [planner.decide(o) for o in observations]


def _decision_key(d):
    r = d.record
    search = None if r.search is None else (r.search.tree, r.search.path, r.search.truncated)
    return (d.command, d.direction, d.trapped, d.searched, r.chosen_sector, r.candidates,
            r.histograms.primary.tolist(), r.histograms.masked.tolist(), search)


@pytest.mark.parametrize(("always_search", "slow_off_nose"), [(False, True), (True, True),
                                                             (True, False)])
def test_vfh_star_decisions_and_search_trees_equal_the_reference(corpus, monkeypatch,
                                                                  always_search,
                                                                  slow_off_nose):
    """Whole VFH* decisions along the recorded flights (hysteresis and previous direction
    evolving) with the compiled kernels, then with the references."""
    config = CONFIG.with_overrides([f"planner.always_search={always_search}",
                                    f"planner.slow_off_nose={slow_off_nose}"])
    groups = corpus.by_world()
    observations = {w: [s.observation(config) for s in group] for w, group in groups.items()}
    fast = {w: _decisions(make_planner("vfh-star", config), obs)
            for w, obs in observations.items()}
    use_references(monkeypatch)
    slow = {w: _decisions(make_planner("vfh-star", config), obs)
            for w, obs in observations.items()}
    searched = 0
    for w in groups:
        for a, b in zip(fast[w], slow[w], strict=True):
            assert _decision_key(a) == _decision_key(b)
            searched += a.searched
    assert searched >= 20


def test_vfh_star_decisions_equal_the_reference_on_random_states(monkeypatch):
    config = CONFIG.with_overrides(["planner.always_search=true"])
    states = list(random_states(150, seed=9))
    observations = [observe(grid, pose, goal, speed=speed)
                    for grid, pose, goal, speed, _ in states]
    fast = [make_planner("vfh-star", config).decide(o) for o in observations]
    use_references(monkeypatch)
    slow = [make_planner("vfh-star", config).decide(o) for o in observations]
    assert [_decision_key(d) for d in fast] == [_decision_key(d) for d in slow]


# ------------------------------------------------------------------ vehicle, tasks, angles

def test_vehicle_step_kernel_equals_the_reference():
    rng = np.random.default_rng(10)
    vehicle = CONFIG.vehicle
    for _ in range(5000):
        state = VehicleState(float(rng.uniform(-5, 5)), float(rng.uniform(-5, 5)),
                             float(rng.uniform(-math.pi, math.pi)),
                             float(rng.choice([0.0, rng.uniform(0, 1.6)])),
                             yaw_rate=float(rng.uniform(-1.2, 1.2)))
        command = Command(float(rng.uniform(-4, 4)), float(rng.uniform(-0.5, 2.0)))
        dt = float(rng.choice([0.01, 0.05]))
        assert step_planar(state, command, dt, vehicle) == \
            step_planar_reference(state, command, dt, vehicle)


def test_goal_choices_kernel_equals_the_numpy_test():
    rng = np.random.default_rng(11)
    component = rng.integers(0, 3, 4000)
    xc, yc = rng.uniform(0, 20, 4000), rng.uniform(0, 20, 4000)
    for s in rng.integers(0, 4000, 50):
        expected = np.flatnonzero((component == component[s])
                                  & (np.hypot(xc - xc[s], yc - yc[s]) >= 7.5))
        assert np.array_equal(goal_choices(component, xc, yc, int(s), 7.5), expected)


def test_scalar_angle_paths_give_the_bits_of_the_array_paths():
    rng = np.random.default_rng(12)
    a = rng.normal(0, 20, 3000)
    b = rng.normal(0, 20, 3000)
    assert [wrap_angle(float(v)) for v in a] == wrap_angle(a).tolist()
    assert [angle_diff(float(u), float(v)) for u, v in zip(a, b, strict=True)] == \
        angle_diff(a, b).tolist()
    assert [sector_delta(float(u), float(v), 72) for u, v in zip(a, b, strict=True)] == \
        sector_delta(a, b, 72).tolist()
    k = rng.integers(-100, 100, 500)
    assert [sector_angle(int(v), 72) for v in k] == sector_angle(k, 72).tolist()


def test_initial_cost_kernel_gives_the_bits_of_the_numpy_reference():
    """Eq. 4.20 for VFH+'s candidates: fractional sectors, the wrap at K, negative yaws,
    the thesis's and other weights."""
    from sonarnav.planning.kernels import initial_costs
    rng = np.random.default_rng(13)
    for trial in range(400):
        n = int(rng.choice([36, 72, 90]))
        mu2, mu3 = float(rng.uniform(0, 5)), float(rng.uniform(0, 5))
        p = CONFIG.planner if trial % 2 else dataclasses.replace(
            CONFIG.planner, n_sectors=n, mu1=mu2 + mu3 + float(rng.uniform(0.01, 5)),
            mu2=mu2, mu3=mu3)
        k = p.n_sectors
        candidates = rng.uniform(0, k, int(rng.integers(0, 9)))
        target, previous = float(rng.uniform(0, k)), float(rng.uniform(0, k))
        yaw = float(rng.uniform(-np.pi, np.pi))
        reference = vfh_plus.initial_cost(candidates, target, yaw, previous, p)
        compiled = initial_costs(candidates, target, yaw / sector_width(k), previous, k,
                                 p.mu1, p.mu2, p.mu3)
        assert compiled.tolist() == np.atleast_1d(reference).tolist()


def test_posts_world_clearance_kernel_equals_the_reference():
    """Thin round posts: many small surface pieces in every bucket."""
    world = posts_world(size_m=6.0)
    rng = np.random.default_rng(13)
    xs, ys = random_points(world, 3000, rng)
    assert np.array_equal(world.clearance(xs, ys), world.clearance_reference(xs, ys))


def test_window_free_distance_kernel_equals_the_reference(corpus):
    """The brake's and the VFH* trigger's free distance, unknown cells blocking or not."""
    table = ActiveWindow.build(CONFIG.planner.window_cells, CONFIG.planner.n_sectors, 0.1,
                               CONFIG.r_obs_m)
    rng = np.random.default_rng(14)
    finite = 0
    states = list(recorded_states(corpus)) + list(random_states(300, seed=15))
    for shared, pose, _, _, _ in states:
        grid = copy.deepcopy(shared)
        if rng.random() < 0.5:
            grid.explored[:] = rng.random(grid.explored.shape) < 0.9
            grid.echoed[:] = rng.random(grid.echoed.shape) < 0.1
        for unknown in (False, True):
            heading = float(rng.uniform(-4, 4))
            radius = float(rng.choice([0.3, CONFIG.r_obs_m]))
            args = (grid, table, pose, heading, radius)
            fast = window_free_distance(*args, unknown_blocks=unknown)
            assert fast == window_free_distance_reference(*args, unknown_blocks=unknown)
            finite += fast < math.inf
    assert finite > 100


@pytest.mark.parametrize("size", [3, 9, 33, 41])
@pytest.mark.parametrize("n_sectors", [8, 36, 72, 90])
@pytest.mark.parametrize("r_obs", [0.0, 0.2, 0.42, 1.5])
def test_incidence_runs_rebuild_the_incidence_table(size, n_sectors, r_obs):
    """The compiled polar view adds each cell's magnitude over one run of sectors."""
    table = ActiveWindow.build(size, n_sectors, 0.1, r_obs)
    first, count = table.incidence_runs        # raises if a row is not one run
    rebuilt = np.zeros_like(table.incidence, dtype=bool)
    for i in range(size * size):
        rebuilt[i, (first[i] + np.arange(count[i])) % n_sectors] = True
    assert np.array_equal(rebuilt, table.incidence.astype(bool))
