"""World.clearance, clearance_field and collides against brute force over every square.

The oracles know nothing of the surface index, the lattice distance transform or the
segment-square formula of ``sonarnav.world.truth``:

* clearance: the point-to-square distance to **every** occupied cell and to every cell
  of a solid ring around the map (the outside of the map is solid);
* collides: the distance from the segment to every such square, found by ternary search
  along the segment (the distance from a moving point to a convex set is a convex
  function of the parameter), against the radius.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from helpers import small_worlds, solid_squares
from sonarnav.geometry import GridGeometry
from sonarnav.world import World, load_world


def inside_map(world, x, y):
    x_min, y_min, x_max, y_max = world.bounds
    return x_min <= x < x_max and y_min <= y < y_max


def reference_clearance(world, x, y):
    """min over every solid square of the point-to-square distance; 0 outside the map."""
    if not inside_map(world, x, y):
        return 0.0
    centres = solid_squares(world)
    half = 0.5 * world.geometry.resolution
    dx = np.maximum(np.abs(x - centres[:, 0]) - half, 0.0)
    dy = np.maximum(np.abs(y - centres[:, 1]) - half, 0.0)
    return float(np.sqrt(dx * dx + dy * dy).min())


def reference_segment_distance(world, p0, p1):
    """min over every solid square of the segment-to-square distance (ternary search)."""
    centres = solid_squares(world)
    half = 0.5 * world.geometry.resolution
    (x0, y0), (x1, y1) = p0, p1

    def dist(t):
        x = x0 + t * (x1 - x0)
        y = y0 + t * (y1 - y0)
        dx = np.maximum(np.abs(x - centres[:, 0]) - half, 0.0)
        dy = np.maximum(np.abs(y - centres[:, 1]) - half, 0.0)
        return np.hypot(dx, dy)

    lo = np.zeros(len(centres))
    hi = np.ones(len(centres))
    for _ in range(100):
        a = lo + (hi - lo) / 3
        b = hi - (hi - lo) / 3
        left = dist(a) <= dist(b)
        hi = np.where(left, b, hi)
        lo = np.where(left, lo, a)
    return float(np.minimum.reduce([dist(lo), dist(hi), dist(np.zeros_like(lo)),
                                    dist(np.ones_like(lo))]).min())


def point_in(world, u, v):
    """The point at fractions (u, v) of the map's extent (outside the map beyond [0, 1])."""
    x_min, y_min, x_max, y_max = world.bounds
    return x_min + u * (x_max - x_min), y_min + v * (y_max - y_min)


fraction = st.floats(-0.2, 1.2, allow_nan=False)


# --- regressions ---------------------------------------------------------------------

def test_clearance_is_exact_where_the_feature_transform_missed_the_nearest_square():
    # The nearest square of this point is not among the feature-transform candidates of
    # its cell and neighbours: the old clearance gave 0.27018 m for 0.26963 m, and the
    # 0.27 m disc at rest was not flagged though it overlaps the obstacle by 0.37 mm.
    world = load_world("course-b")
    x, y = 14.2657, 10.8373
    expected = reference_clearance(world, x, y)
    assert expected == pytest.approx(0.26963, abs=1e-5)
    assert world.clearance(x, y) == pytest.approx(expected, abs=1e-9)
    assert world.clearance(np.array([x]), np.array([y]))[0] == pytest.approx(expected,
                                                                             abs=1e-9)
    assert world.collides((x, y), (x, y), 0.27)
    assert not world.collides((x, y), (x, y), expected - 1e-7)


def test_collides_catches_a_graze_between_the_old_sample_points():
    # A 0.024 m step passing the corner (1, 1) of a single-cell obstacle at 0.2699 m:
    # the 0.27 m disc overlaps the corner by 0.1 mm at the middle of the step, while
    # both ends are 0.27017 m from it (the old test sampled only the ends).
    geometry = GridGeometry(0.0, 0.0, 0.05, 40, 40)
    occupied = np.zeros(geometry.shape, dtype=bool)
    occupied[20, 20] = True                                      # square [1, 1.05]^2
    world = World(occupied, geometry)
    normal = np.array([1.0, 1.0]) / math.sqrt(2.0)
    along = np.array([1.0, -1.0]) / math.sqrt(2.0)
    foot = np.array([1.0, 1.0]) - 0.2699 * normal
    p0, p1 = foot - 0.012 * along, foot + 0.012 * along
    assert world.clearance(*p0) == pytest.approx(math.hypot(0.2699, 0.012))
    assert world.clearance(*p1) > 0.27
    assert world.collides(tuple(p0), tuple(p1), 0.27)
    assert not world.collides(tuple(p0), tuple(p1), 0.2698)
    assert reference_segment_distance(world, p0, p1) == pytest.approx(0.2699, abs=1e-9)


# --- properties ----------------------------------------------------------------------

@settings(max_examples=150, deadline=None)
@given(world=small_worlds(), u=st.lists(fraction, min_size=1, max_size=8),
       v=st.lists(fraction, min_size=1, max_size=8))
def test_clearance_equals_brute_force(world, u, v):
    n = min(len(u), len(v))
    points = [point_in(world, a, b) for a, b in zip(u[:n], v[:n], strict=True)]
    expected = [reference_clearance(world, x, y) for x, y in points]
    got_one = [world.clearance(x, y) for x, y in points]
    got_all = world.clearance(np.array([p[0] for p in points]), np.array([p[1] for p in points]))
    np.testing.assert_allclose(got_one, expected, rtol=0, atol=1e-9)
    np.testing.assert_allclose(got_all, expected, rtol=0, atol=1e-9)


@settings(max_examples=50, deadline=None)
@given(world=small_worlds())
def test_clearance_field_equals_brute_force_at_cell_centres(world):
    g = world.geometry
    xc, yc = g.cell_to_world(np.arange(g.width), np.arange(g.height))
    expected = np.array([[reference_clearance(world, x, y) for x in xc] for y in yc])
    np.testing.assert_allclose(world.clearance_field, expected, rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(world.clearance(xc[None, :], yc[:, None]), expected,
                               rtol=0, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(world=small_worlds(), a=st.tuples(fraction, fraction), b=st.tuples(fraction, fraction),
       scale=st.floats(0.0, 0.5))
def test_collides_equals_brute_force(world, a, b, scale):
    p0, p1 = point_in(world, *a), point_in(world, *b)
    radius = scale * max(world.size_m)
    if not (inside_map(world, *p0) and inside_map(world, *p1)):
        assert world.collides(p0, p1, radius)              # the outside is solid
        return
    distance = reference_segment_distance(world, p0, p1)
    assume(distance == 0.0 or abs(distance - radius) > 1e-9)
    assert world.collides(p0, p1, radius) == (distance < radius or distance == 0.0)


def nearest_solid_point(world, x, y):
    """The point (m) of the solid squares nearest to (x, y), by brute force."""
    centres = solid_squares(world)
    half = 0.5 * world.geometry.resolution
    qx = np.clip(x, centres[:, 0] - half, centres[:, 0] + half)
    qy = np.clip(y, centres[:, 1] - half, centres[:, 1] + half)
    k = int(np.argmin(np.hypot(qx - x, qy - y)))
    return np.array([qx[k], qy[k]])


@settings(max_examples=150, deadline=None)
@given(world=small_worlds(), data=st.data(), length=st.floats(0.0, 2.0),
       shift=st.floats(-0.5, 0.5))
def test_collides_flips_at_the_exact_distance_of_a_passing_step(world, data, length, shift):
    # A step through a free point, square to the direction of its nearest solid point, so
    # it passes that point sideways with its closest approach inside the step (where
    # sampling the segment is weakest): the disc collides for a radius just above the
    # exact segment distance and not just below it.
    free = np.argwhere(~world.occupied)
    assume(len(free) > 0)
    iy, ix = free[data.draw(st.integers(0, len(free) - 1))]
    u, v = data.draw(st.tuples(st.floats(0.001, 0.999), st.floats(0.001, 0.999)))
    g = world.geometry
    middle = np.array([g.origin_x + (ix + u) * g.resolution,
                       g.origin_y + (iy + v) * g.resolution])
    away = middle - nearest_solid_point(world, *middle)
    along = np.array([-away[1], away[0]]) / np.hypot(*away)
    p0 = tuple(middle + (shift - 0.5) * length * g.resolution * along)
    p1 = tuple(middle + (shift + 0.5) * length * g.resolution * along)
    assume(inside_map(world, *p0) and inside_map(world, *p1))
    distance = reference_segment_distance(world, p0, p1)
    assume(distance > 1e-6)
    assert not world.collides(p0, p1, distance - 1e-7)
    assert world.collides(p0, p1, distance + 1e-7)
    assert world.collides(p0, p1, 0.0) is False


@pytest.mark.parametrize("name", ["unstructured", "course-b"])
def test_clearance_equals_brute_force_in_builtin_worlds(name):
    # random points all over a built-in world against every solid cell that touches
    # free space (any nearest solid point lies on one of them), ring included
    world = load_world(name)
    g = world.geometry
    padded = np.pad(world.occupied, 1, constant_values=True)
    free_around = np.zeros_like(padded)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            shifted = np.roll(~padded, (dy, dx), axis=(0, 1))
            free_around |= shifted
    iy, ix = np.nonzero(padded & free_around)
    cx = g.origin_x + (ix - 0.5) * g.resolution
    cy = g.origin_y + (iy - 0.5) * g.resolution
    half = 0.5 * g.resolution
    rng = np.random.default_rng(11)
    x_min, y_min, x_max, y_max = world.bounds
    points = rng.uniform([x_min, y_min], [x_max, y_max], size=(6000, 2))
    expected = np.empty(len(points))
    for lo in range(0, len(points), 250):
        p = points[lo:lo + 250]
        dx = np.maximum(np.abs(p[:, :1] - cx) - half, 0.0)
        dy = np.maximum(np.abs(p[:, 1:] - cy) - half, 0.0)
        expected[lo:lo + 250] = np.sqrt((dx * dx + dy * dy).min(axis=1))
    cell = world.occupied[np.floor((points[:, 1] - g.origin_y) / g.resolution).astype(int),
                          np.floor((points[:, 0] - g.origin_x) / g.resolution).astype(int)]
    expected[cell] = 0.0
    np.testing.assert_allclose(world.clearance(points[:, 0], points[:, 1]), expected,
                               rtol=0, atol=1e-9)
    for (x, y), e in zip(points[:300], expected[:300], strict=True):
        assert world.clearance(float(x), float(y)) == pytest.approx(e, abs=1e-9)
