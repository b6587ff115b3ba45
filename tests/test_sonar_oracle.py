"""nearest_echo against a brute-force oracle over every solid square of small worlds.

The oracle knows nothing of the surface index, the stretches or the edge rays of
``sonarnav.sensing.sonar``: it clips **every** solid square (occupied cells and a ring of
cells around the map; the outside of the map is solid) by the half-planes of the beam
(Sutherland–Hodgman), takes the distance from the sensor to each clipped polygon, keeps
those within range and returns the least. The oracle itself is checked against dense
sampling of the squares' boundaries with ``Beam.contains``.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from helpers import small_worlds, solid_squares
from sonarnav.config import SonarConfig
from sonarnav.geometry import GridGeometry
from sonarnav.sensing.sonar import Beam, nearest_echo
from sonarnav.world import World, load_world

BEAM = Beam.from_config(SonarConfig())


@st.composite
def beams(draw, size):
    """The EZ4 beam or a random one scaled to a world of extent ``size`` (m)."""
    if draw(st.booleans()):
        return BEAM
    far = draw(st.floats(0.05, 1.5)) * size
    return Beam(draw(st.floats(0.05, 1.5)), draw(st.floats(0.01, 1.0)) * size,
                0.5 * far, far)




def clip(polygon, a, b, c):
    """The part of a convex polygon (list of (x, y)) where a·x + b·y <= c."""
    out = []
    for i, p in enumerate(polygon):
        q = polygon[(i + 1) % len(polygon)]
        dp = a * p[0] + b * p[1] - c
        dq = a * q[0] + b * q[1] - c
        if dp <= 0:
            out.append(p)
        if (dp < 0 < dq) or (dq < 0 < dp):
            t = dp / (dp - dq)
            out.append((p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])))
    return out


def distance_to_polygon(polygon):
    """Distance from the origin to a convex polygon that does not hold it inside."""
    best = math.inf
    for i, p in enumerate(polygon):
        q = polygon[(i + 1) % len(polygon)]
        ex, ey = q[0] - p[0], q[1] - p[1]
        ee = ex * ex + ey * ey
        t = 0.0 if ee == 0 else min(1.0, max(0.0, -(p[0] * ex + p[1] * ey) / ee))
        best = min(best, math.hypot(p[0] + t * ex, p[1] + t * ey))
    return best


def reference_echo(centres, half, x, y, heading, beam):
    """Least distance from (x, y) to the part of any square inside the beam."""
    c, s = math.cos(heading), math.sin(heading)
    tan_a = math.tan(beam.half_angle)
    w = beam.max_half_width_m
    # with f = c·x + s·y (forward), l = c·y − s·x (lateral), relative to the sensor:
    planes = [(-c, -s, 0.0),                        # f >= 0
              (-s - c * tan_a, c - s * tan_a, 0.0),  # l <= f·tan(a)
              (s - c * tan_a, -c - s * tan_a, 0.0),  # -l <= f·tan(a)
              (-s, c, w),                            # l <= w
              (s, -c, w)]                            # -l <= w
    best = math.inf
    for cx, cy in centres:
        dx, dy = cx - x, cy - y
        if abs(dx) <= half and abs(dy) <= half:
            return 0.0                               # the sensor is in or on a square
        polygon = [(dx - half, dy - half), (dx + half, dy - half), (dx + half, dy + half),
                   (dx - half, dy + half)]
        for plane in planes:
            polygon = clip(polygon, *plane)
            if not polygon:
                break
        if polygon:
            best = min(best, distance_to_polygon(polygon))
    return best if best <= beam.max_range_m else math.inf


def world_echo(world, x, y, heading, beam):
    """The oracle on a world: the outside of the map is solid, and a sensor in or within
    1 nm of a solid square reads 0."""
    x_min, y_min, x_max, y_max = world.bounds
    if not (x_min <= x < x_max and y_min <= y < y_max):
        return 0.0
    centres = solid_squares(world)
    half = 0.5 * world.geometry.resolution
    dx = np.maximum(np.abs(x - centres[:, 0]) - half, 0.0)
    dy = np.maximum(np.abs(y - centres[:, 1]) - half, 0.0)
    if np.hypot(dx, dy).min() <= 1e-9:
        return 0.0
    return reference_echo(centres, half, x, y, heading, beam)


def assert_same_echo(got, expected):
    if math.isinf(expected):
        assert got == math.inf
    else:
        # 10 nm: a sensor nanometres from a wall, where the kernel and the oracle part on
        # rounding (the sonar reports whole inches)
        assert got == pytest.approx(expected, abs=1e-8)


# --- the oracle itself ---------------------------------------------------------------

@pytest.mark.parametrize("seed", range(4))
def test_oracle_agrees_with_dense_sampling_of_the_square_boundaries(seed):
    rng = np.random.default_rng(seed)
    geometry = GridGeometry(0.0, 0.0, 0.1, 12, 10)
    world = World(rng.random(geometry.shape) < 0.15, geometry)
    centres = solid_squares(world)
    half = 0.05
    # every square's boundary at 0.1 mm
    u = np.arange(0.0, 2 * half, 1e-4)
    edge = np.concatenate([np.column_stack([u - half, np.full_like(u, -half)]),
                           np.column_stack([np.full_like(u, half), u - half]),
                           np.column_stack([half - u, np.full_like(u, half)]),
                           np.column_stack([np.full_like(u, -half), half - u])])
    samples = (centres[:, None, :] + edge[None, :, :]).reshape(-1, 2)
    beam = Beam(math.radians(30), 0.5, 0.05, 1.0)
    checked = 0
    for _ in range(30):
        x, y = rng.uniform([0.0, 0.0], [1.2, 1.0])
        if world.occupied[int(y / 0.1), int(x / 0.1)]:
            continue
        heading = rng.uniform(-math.pi, math.pi)
        mask, rho = beam.contains(samples[:, 0] - x, samples[:, 1] - y, heading)
        sampled = rho[mask].min() if mask.any() else math.inf
        expected = world_echo(world, x, y, heading, beam)
        if math.isinf(expected):
            assert math.isinf(sampled)
        else:
            assert expected <= sampled + 1e-12            # samples are surface points
            assert sampled == pytest.approx(expected, abs=1e-3)
        checked += 1
    assert checked > 10


# --- properties ----------------------------------------------------------------------

@settings(max_examples=200, deadline=None)
@given(world=small_worlds(max_cells=14, max_density=0.5), data=st.data(),
       u=st.floats(-0.1, 1.1), v=st.floats(-0.1, 1.1), heading=st.floats(-math.pi, math.pi))
def test_nearest_echo_equals_brute_force(world, data, u, v, heading):
    beam = data.draw(beams(max(world.size_m)))
    x_min, y_min, x_max, y_max = world.bounds
    x, y = x_min + u * (x_max - x_min), y_min + v * (y_max - y_min)
    got = nearest_echo(world.surface, x, y, heading, beam)
    assert_same_echo(got, world_echo(world, x, y, heading, beam))


@settings(max_examples=100, deadline=None)
@given(points=st.lists(st.tuples(st.floats(-3, 3), st.floats(-3, 3)), min_size=1,
                       max_size=30),
       heading=st.floats(-math.pi, math.pi), x=st.floats(-1, 1), y=st.floats(-1, 1))
def test_nearest_echo_of_points_equals_brute_force(points, heading, x, y):
    beam = Beam(math.radians(30), 0.6096, 0.1524, 3.0)
    got = nearest_echo(np.array(points), x, y, heading, beam)
    assert_same_echo(got, reference_echo(points, 0.0, x, y, heading, beam))


def test_nearest_echo_equals_brute_force_in_a_course():
    # random free poses in a built-in course, against every solid cell in the beam's
    # bounding rectangle (expanded by half a cell diagonal: no square outside it can
    # meet the beam)
    world = load_world("course-c")
    g = world.geometry
    half = 0.5 * g.resolution
    centres = solid_squares(world)
    rng = np.random.default_rng(5)
    x_min, y_min, x_max, y_max = world.bounds
    done = 0
    while done < 60:
        x, y = rng.uniform([x_min, y_min], [x_max, y_max])
        if world.clearance(x, y) <= 0.0:
            continue
        heading = rng.uniform(-math.pi, math.pi)
        c, s = math.cos(heading), math.sin(heading)
        dx, dy = centres[:, 0] - x, centres[:, 1] - y
        margin = half * math.sqrt(2.0)
        near = ((np.abs(dy * c - dx * s) <= BEAM.max_half_width_m + margin)
                & (dx * c + dy * s >= -margin)
                & (dx * c + dy * s <= BEAM.max_range_m + margin))
        expected = reference_echo(centres[near], half, x, y, heading, BEAM)
        assert_same_echo(nearest_echo(world.surface, x, y, heading, BEAM), expected)
        done += 1
