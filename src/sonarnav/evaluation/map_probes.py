"""Two probes of how sharp the certainty map is: does a door stay open, does a post shrink?

*Door*: a wall across the world with one door of width ``w``; the vehicle flies a fixed
route (``RouteFollower``, blind to the map) that approaches the door or passes along the
wall, and at the end of the route the map is read along the wall: the door is *open* when
the run of cells below the occupancy threshold between the jambs, in every map row that
meets the wall, is at least ``need_m`` wide (default ``2·(r_quadrotor + r_buffer)``: the
VFH+ enlargement of eq. 4.8 leaves a free sector only then).

*Post*: one thin post (0.1 m) in open space, circled by the route so that it is seen from
every side; the mapped size is the extent of the occupied cells near the post.

Both run the full simulator (sonar noise, pan schedule, the grid model of
``config.grid.model``), so they measure the map a planner would be given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sonarnav import detmath
from sonarnav.config import Config
from sonarnav.evaluation.survey import RouteFollower
from sonarnav.geometry import Pose
from sonarnav.mapping.certainty import CertaintyGrid
from sonarnav.sim import run_episode
from sonarnav.world.shapes import Shape, ShapeWorld
from sonarnav.world.truth import World

DOOR_WORLD_M = (8.0, 10.0)   # width, height of the door world (m)
WALL_Y_M = 6.0               # centre line of the wall (m)
WALL_THICKNESS_M = 0.2
DOOR_X_M = 4.0               # centre of the door (m)
POST_XY_M = (4.0, 4.0)
POST_RADIUS_M = 0.05


def door_world(width_m: float) -> World:
    """An 8 × 10 m world with a 0.2 m wall at y = 6 m and a door of ``width_m`` at x = 4 m."""
    x0, x1 = DOOR_X_M - width_m / 2, DOOR_X_M + width_m / 2
    t = WALL_THICKNESS_M / 2
    shapes = (Shape("wall", {"from": [0.0, WALL_Y_M], "to": [DOOR_WORLD_M[0], WALL_Y_M],
                             "thickness": WALL_THICKNESS_M}),
              Shape("rect", {"min": [x0, WALL_Y_M - t - 0.01],
                             "max": [x1, WALL_Y_M + t + 0.01]}, solid=False))
    return ShapeWorld(f"door-{width_m:g}m", "map", f"a wall with a {width_m:g} m door",
                      (0.0, 0.0, *DOOR_WORLD_M), 0.05, None, None, shapes).build()


def door_routes() -> list[tuple[Pose, list[tuple[float, float]]]]:
    """The fixed places the door is seen from: five approaches from 4 m below the wall
    (offset −2 … 2 m) to 1.2 m in front of the door, each followed by a look from 0.5 m
    to either side and a step towards it, to 0.9 m (the probing a vehicle would do
    before a door; the last point is the goal, which the route must not pass before), and
    two passes along the wall 1.5 m in front of it (eastward and westward). Each is
    ``(start pose, waypoints)``."""
    x, y = DOOR_X_M, WALL_Y_M - 1.2
    look = [(x, y), (x - 0.5, y), (x + 0.5, y), (x, y + 0.3)]
    routes = []
    for dx in (-2.0, -1.0, 0.0, 1.0, 2.0):
        start = (DOOR_X_M + dx, 2.0)
        routes.append((Pose(*start, detmath.atan2(y - start[1], x - start[0])), look))
    y = WALL_Y_M - 1.5
    routes.append((Pose(1.0, y, 0.0), [(7.0, y)]))
    routes.append((Pose(7.0, y, math.pi), [(1.0, y)]))
    return routes


def door_gap_m(grid: CertaintyGrid, width_m: float) -> float:
    """The free width (m) the map leaves in the doorway: in each map row whose cell meets
    the wall, the run of cells below the threshold that contains the cell nearest the
    door's centre (0 when that cell is occupied), times the cell size; the least over the
    rows (the passage must be clear through the whole wall). ``width_m`` bounds the
    search to the door and its jambs."""
    g = grid.geometry
    h = g.resolution
    t = WALL_THICKNESS_M / 2
    rows = [iy for iy in range(g.height)
            if abs(g.origin_y + (iy + 0.5) * h - WALL_Y_M) < t + h / 2]
    ix_c, _ = g.world_to_cell(DOOR_X_M, WALL_Y_M)
    reach = math.ceil(width_m / h) + 2
    occupied = grid.occupied
    gap = math.inf
    for iy in rows:
        row = occupied[iy]
        if row[ix_c]:
            return 0.0
        lo = hi = ix_c
        while lo - 1 >= max(ix_c - reach, 0) and not row[lo - 1]:
            lo -= 1
        while hi + 1 <= min(ix_c + reach, g.width - 1) and not row[hi + 1]:
            hi += 1
        gap = min(gap, (hi - lo + 1) * h)
    return float(gap)


def fly_route(world: World, start: Pose, waypoints, config: Config, seed: int, *,
              record: bool = False):
    """Fly ``waypoints`` from ``start`` with ``RouteFollower`` (blind to the map) until
    within 0.1 m of the last one (``sim.goal_tolerance_m`` = 0.1, so that a route that
    comes near its last point earlier goes on); returns the ``Episode``."""
    config = config.with_overrides(["sim.goal_tolerance_m=0.1"])
    return run_episode(world, RouteFollower(waypoints, config), config,
                       np.random.default_rng(seed), start=start, goal=waypoints[-1],
                       record=record)


@dataclass(frozen=True)
class DoorTrial:
    """One flight past a door: the route index, the seed and the mapped gap (m)."""

    width_m: float
    route: int
    seed: int
    gap_m: float


def door_trials(width_m: float, config: Config, seeds=(0, 1, 2)) -> list[DoorTrial]:
    """Fly every route of :func:`door_routes` once per seed past a door of ``width_m``
    and measure :func:`door_gap_m` at the end of each (``config.grid.model`` decides the
    map)."""
    world = door_world(width_m)
    trials = []
    for k, (start, waypoints) in enumerate(door_routes()):
        for seed in seeds:
            episode = fly_route(world, start, waypoints, config, seed)
            trials.append(DoorTrial(width_m, k, seed, door_gap_m(episode.grid, width_m)))
    return trials


def post_world() -> World:
    """A 8 × 8 m world with one post of 0.1 m diameter at (4, 4)."""
    shapes = (Shape("circle", {"center": list(POST_XY_M), "radius": POST_RADIUS_M}),)
    return ShapeWorld("post-0.1m", "map", "one 0.1 m post", (0.0, 0.0, 8.0, 8.0), 0.05,
                      None, None, shapes).build()


def post_route(radius_m: float = 1.5) -> tuple[Pose, list[tuple[float, float]]]:
    """A square of half-side ``radius_m`` around the post, flown anticlockwise from its
    lower-left corner back to the middle of its left side, so that the post is seen from
    every side. Returns ``(start pose, waypoints)``."""
    px, py = POST_XY_M
    r = radius_m
    return Pose(px - r, py - r, 0.0), [(px + r, py - r), (px + r, py + r), (px - r, py + r),
                                       (px - r, py)]


@dataclass(frozen=True)
class PostSize:
    """The mapped post: occupied cells within ``near_m`` of it, their largest extent (m,
    between the outer edges of the two farthest cells; 0 when none) and whether the cell
    holding the post is occupied."""

    cells: int
    extent_m: float
    found: bool


def post_size(grid: CertaintyGrid, near_m: float = 1.0) -> PostSize:
    """Measure the mapped post of :func:`post_world` on ``grid``."""
    g = grid.geometry
    iy, ix = np.nonzero(grid.occupied)
    x, y = g.cell_to_world(ix, iy)
    near = detmath.hypot_array(x - POST_XY_M[0], y - POST_XY_M[1]) <= near_m
    x, y = np.asarray(x)[near], np.asarray(y)[near]
    if len(x) == 0:
        extent = 0.0
    else:
        d = detmath.hypot_array(x[:, None] - x[None, :], y[:, None] - y[None, :])
        extent = float(d.max()) + g.resolution
    px, py = g.world_to_cell(*POST_XY_M)
    found = bool(grid.occupied[max(py - 1, 0):py + 2, max(px - 1, 0):px + 2].any())
    return PostSize(len(x), extent, found)


def post_trials(config: Config, seeds=(0, 1, 2)) -> list[PostSize]:
    """Circle the post once per seed and measure :func:`post_size` at the end."""
    world = post_world()
    start, waypoints = post_route()
    out = []
    for seed in seeds:
        episode = fly_route(world, start, waypoints, config, seed)
        out.append(post_size(episode.grid))
    return out
