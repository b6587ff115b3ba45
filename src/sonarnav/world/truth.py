"""Ground-truth worlds: a fine occupancy grid, exact clearance and collision queries.

A ``World`` is what the simulated sonars see and what collisions are judged against. It
is a boolean grid ``occupied[iy, ix]`` (row 0 at the bottom, ``geometry`` module) on a
fine truth grid (0.05 m for the built-in worlds); **everything outside the map is solid**.
Every occupied cell is a closed solid square; a solid ring of cells surrounds the map.

Derived data, each built once on first use:

* ``surface`` (:class:`Surface`): the solid squares that touch free space across an edge
  (4-neighbourhood), ring included, with a ``scipy.spatial.cKDTree`` over their centres.
  For a point outside the solid, the nearest solid point always lies on one of them (it
  is on the boundary of the solid, and of the squares that contain a boundary point one
  has a free edge neighbour), so exact distances need only these squares;
* *clearance*: the exact distance (m) from a point to the nearest solid square, 0 inside
  obstacles and outside the map. At every cell centre it comes from one Euclidean
  distance transform on the lattice of half cells (the point of a square nearest to a
  cell centre is a corner or an edge midpoint of the square, so it lies on that lattice),
  with the nearest solid point ``q`` of each centre: ``clearance_field``. For any point
  ``p`` of a free cell, ``|p − q|`` (``q`` of the cell's centre) bounds its clearance
  from above, so its nearest square is among the surface squares whose centre lies
  within ``|p − q| + res/√2`` of ``p`` (a square lies within ``res/√2`` of its centre):
  one tree query, then the exact point-to-square distance over those;
* ``collides``: exact swept-disc test, the distance between the segment and the surface
  squares near it against the radius;
* *obstacle points*: centres of occupied cells that touch free space (8-neighbourhood),
  including the ring of solid cells just outside the map, so maps can be scored against
  them.

Shape worlds (YAML files of rectangles, circles, polygons and walls) are read by
``sonarnav.world.shapes``.
"""


from __future__ import annotations

import math
from functools import cached_property
from itertools import chain

import numpy as np
from scipy import ndimage

from sonarnav import detmath
from sonarnav.geometry import GridGeometry, Pose
from sonarnav.world.kernels import many_clearance, point_clearance, segment_touches
from sonarnav.world.surface import Surface, segment_square_distance

KINDS = ("scenario", "course", "demo", "map", "barn")
DEFAULT_RESOLUTION_M = 0.05
EDGE_TOLERANCE_M = 1e-9
_SLACK_M = 1e-6   # added to search radii so rounding never drops the deciding square


class WorldError(ValueError):
    """A world or map that cannot be built or read; the message names the file and key."""


def point_xy(point) -> tuple[float, float]:
    """``(x, y)`` of a ``Pose`` or of a sequence ``(x, y, ...)``."""
    if isinstance(point, Pose):
        return point.x, point.y
    return float(point[0]), float(point[1])


class World:
    """Ground truth: occupancy on a fine grid plus start, goal and a description.

    Parameters
    ----------
    occupied : array_like of bool, shape (height, width)
        ``occupied[iy, ix]``, row 0 at the bottom. Copied and made read-only.
    geometry : GridGeometry
        Placement of the grid; its shape must match ``occupied``.
    name, kind, description : str
        ``kind`` is one of ``KINDS``.
    start : Pose, optional
        Default start pose; must lie inside the map and not in an obstacle.
    goal : (float, float), optional
        Default goal (m); must lie inside the map and not in an obstacle.
    route : sequence of (float, float), optional
        Waypoints (m) of a fixed survey route from ``start`` (used to measure mapping
        quality along a repeatable flight).
    """

    def __init__(self, occupied, geometry: GridGeometry, *, name: str = "map",
                 kind: str = "map", start: Pose | None = None,
                 goal: tuple[float, float] | None = None, description: str = "",
                 route=()) -> None:
        grid = np.array(occupied, dtype=bool)
        if grid.shape != geometry.shape:
            raise WorldError(f"world {name!r}: occupied has shape {grid.shape}, "
                             f"geometry expects {geometry.shape}")
        if kind not in KINDS:
            raise WorldError(f"world {name!r}: kind must be one of {', '.join(KINDS)}, "
                             f"got {kind!r}")
        grid.setflags(write=False)
        self.occupied = grid
        self.geometry = geometry
        self.name = name
        self.kind = kind
        self.description = description
        self.start = start
        self.goal = None if goal is None else (float(goal[0]), float(goal[1]))
        self.route = tuple((float(x), float(y)) for x, y in route)
        for label, point in (("start", start), ("goal", self.goal)):
            if point is None:
                continue
            x, y = point_xy(point)
            if not geometry.contains_point(x, y):
                raise WorldError(f"world {name!r}: {label} ({x:g}, {y:g}) lies outside the "
                                 f"bounds {self.bounds}")
            if self.occupied[geometry.world_to_cell(x, y)[::-1]]:
                raise WorldError(f"world {name!r}: {label} ({x:g}, {y:g}) is inside an "
                                 f"obstacle")

    def __repr__(self) -> str:
        width, height = self.size_m
        return f"World({self.name!r}, kind={self.kind!r}, {width:g} m x {height:g} m)"

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(x_min, y_min, x_max, y_max)`` of the map (m)."""
        x_min, x_max, y_min, y_max = self.geometry.extent
        return (x_min, y_min, x_max, y_max)

    @property
    def size_m(self) -> tuple[float, float]:
        """``(width, height)`` of the map (m)."""
        x_min, y_min, x_max, y_max = self.bounds
        return (x_max - x_min, y_max - y_min)

    @cached_property
    def _solid(self) -> np.ndarray:
        """The grid with a one-cell solid ring around it: shape (height + 2, width + 2)."""
        return np.pad(self.occupied, 1, constant_values=True)

    @cached_property
    def surface(self) -> Surface:
        """Solid squares (ring included) with a free edge neighbour: see :class:`Surface`."""
        solid = self._solid
        cross = ndimage.generate_binary_structure(2, 1)
        boundary = solid & ~ndimage.binary_erosion(solid, structure=cross, border_value=1)
        iy, ix = np.nonzero(boundary)
        g = self.geometry
        centres = np.column_stack([g.origin_x + (ix - 0.5) * g.resolution,
                                   g.origin_y + (iy - 0.5) * g.resolution])
        return Surface(centres, 0.5 * g.resolution, geometry=g, occupied=self.occupied)

    @cached_property
    def _centre_nearest(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact clearance (m) of every cell centre and the nearest solid point (m) to it.

        ``(distance, x, y)``, float64 arrays ``[iy, ix]``; in an occupied cell the distance
        is 0 and the point is the centre itself. A Euclidean distance transform on the
        lattice of half cells of the padded grid: a lattice point is solid when it lies
        in a solid square; the nearest point of any square to a cell centre is a lattice
        point, so the transform is exact there.
        """
        solid = self._solid
        rows, cols = solid.shape
        lattice = np.zeros((2 * rows + 1, 2 * cols + 1), dtype=bool)
        for dy in range(3):
            for dx in range(3):
                lattice[dy:dy + 2 * rows:2, dx:dx + 2 * cols:2] |= solid
        g = self.geometry
        step = 0.5 * g.resolution
        distance, (ly, lx) = ndimage.distance_transform_edt(~lattice, sampling=step,
                                                            return_indices=True)
        centres = (slice(3, 2 * g.height + 3, 2), slice(3, 2 * g.width + 3, 2))
        # lattice index k is at origin + (k / 2 − 1) cells (the padding adds one cell)
        out = (np.ascontiguousarray(distance[centres]),
               g.origin_x + (lx[centres] - 2) * step,
               g.origin_y + (ly[centres] - 2) * step)
        for array in out:
            array.setflags(write=False)
        return out

    @cached_property
    def clearance_field(self) -> np.ndarray:
        """Clearance (m, float32 ``[iy, ix]``) of every cell centre; 0 in obstacles.

        Exact (one distance transform on the lattice of half cells), so equal to
        ``clearance`` at the cell centres to float32 rounding.
        """
        field_m = self._centre_nearest[0].astype(np.float32)
        field_m.setflags(write=False)
        return field_m

    def clearance(self, x, y):
        """Distance (m) from the point(s) to the nearest obstacle surface (exact).

        Parameters
        ----------
        x, y : float or array_like
            Point coordinates (m), broadcast together.

        Returns
        -------
        float or ndarray
            The distance to the nearest solid square (occupied cells and the solid
            outside of the map); 0 inside obstacles and outside the map (a point on the
            upper or right edge of the map counts as outside, ``contains_point``).
        """
        if isinstance(x, float | int) and isinstance(y, float | int):
            return point_clearance(float(x), float(y), math.inf, *self._point_tables)
        return self.clearance_below(x, y, math.inf)

    def clearance_below(self, x, y, cap_m: float):
        """``min(clearance, cap_m)`` (m) of the point(s): exact where the clearance is below
        ``cap_m``, ``cap_m`` elsewhere; cheaper than ``clearance`` far from obstacles, and
        all a threshold test at a distance below ``cap_m`` needs."""
        xs, ys = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        dist = many_clearance(np.ascontiguousarray(xs.ravel()),
                              np.ascontiguousarray(ys.ravel()), float(cap_m),
                              *self._point_tables).reshape(xs.shape)
        if dist.ndim == 0:
            return float(dist)
        return dist

    @cached_property
    def _point_tables(self) -> tuple:
        """The arrays and constants the clearance kernels take after the point, gathered
        once: ``(grid, occupied, half, buckets, bound, start, xs, ys)``."""
        surface = self.surface
        g = self.geometry
        b = surface.buckets
        grid = np.array([*g.extent, g.resolution, g.width, g.height, _SLACK_M])
        return (grid, self.occupied, surface.half, b.params, b.bound, b.start, b.xs, b.ys)

    def clearance_reference(self, x, y) -> np.ndarray:
        """:meth:`clearance` of the points (m; flattened) with a k-d tree query and NumPy,
        the search reach from the nearest solid point of each cell centre (the distance
        transform behind ``clearance_field``): the oracle of the compiled kernels."""
        xs = np.asarray(x, dtype=float).ravel()
        ys = np.asarray(y, dtype=float).ravel()
        g = self.geometry
        out = np.zeros(xs.shape)
        where = np.flatnonzero(g.contains_point(xs, ys))
        px, py = xs[where], ys[where]
        ix = np.minimum(np.floor((px - g.origin_x) / g.resolution).astype(np.intp),
                        g.width - 1)
        iy = np.minimum(np.floor((py - g.origin_y) / g.resolution).astype(np.intp),
                        g.height - 1)
        free = ~self.occupied[iy, ix]
        where, px, py, ix, iy = where[free], px[free], py[free], ix[free], iy[free]
        if where.size == 0:
            return out
        surface = self.surface
        half = surface.half
        _, near_x, near_y = self._centre_nearest
        reach = (detmath.hypot_array(px - near_x[iy, ix], py - near_y[iy, ix])
                 + half * math.sqrt(2.0) + _SLACK_M)
        found = surface.tree.query_ball_point(np.column_stack([px, py]), reach,
                                              return_sorted=False)
        counts = np.fromiter(map(len, found), dtype=np.intp, count=len(found))
        if not counts.all():  # the nearest square always lies within reach
            raise RuntimeError("World.clearance: a search found no surface square")
        index = np.fromiter(chain.from_iterable(found), dtype=np.intp,
                            count=int(counts.sum()))
        centres = surface.centres[index]
        dx = np.maximum(np.abs(np.repeat(px, counts) - centres[:, 0]) - half, 0.0)
        dy = np.maximum(np.abs(np.repeat(py, counts) - centres[:, 1]) - half, 0.0)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        out[where] = np.sqrt(np.minimum.reduceat(dx * dx + dy * dy, starts))
        return out

    def collides(self, p0, p1, radius: float) -> bool:
        """True if a disc of ``radius`` (m) moved along p0 → p1 touches an obstacle.

        Exact: the swept disc touches the solid iff the distance between the segment and
        the solid (occupied squares and the outside of the map) is below ``radius``, or
        is 0 for ``radius`` 0. An end outside the map or in an occupied cell collides.
        ``p0``, ``p1`` are ``Pose`` or ``(x, y)`` (m).
        """
        ends = self._swept_ends(p0, p1, radius)
        if ends is None:
            return True
        x0, y0, x1, y1, reach = ends
        surface = self.surface
        b = surface.buckets
        return segment_touches(x0, y0, x1, y1, radius, reach, surface.half, b.params, b.start,
                               b.xs, b.ys)

    def _swept_ends(self, p0, p1, radius: float):
        """``(x0, y0, x1, y1, reach)`` of a swept-disc test, or None when an end is in the
        solid (a collision). Both ends free, the segment's nearest solid point (or its
        first contact) lies on a surface square whose centre is within ``reach`` = half
        the segment + radius + res/√2 (+ slack) of the segment's midpoint."""
        if not (math.isfinite(radius) and radius >= 0):
            raise ValueError(f"collides: radius must be a finite number >= 0 m, "
                             f"got {radius!r}")
        x0, y0 = point_xy(p0)
        x1, y1 = point_xy(p1)
        surface = self.surface
        if surface.solid_at(x0, y0) or surface.solid_at(x1, y1):
            return None
        reach = 0.5 * detmath.hypot(x1 - x0, y1 - y0) + radius + surface.half * math.sqrt(2.0)
        return x0, y0, x1, y1, reach + _SLACK_M

    def collides_reference(self, p0, p1, radius: float) -> bool:
        """:meth:`collides` with a k-d tree query and NumPy (the oracle of the kernel)."""
        ends = self._swept_ends(p0, p1, radius)
        if ends is None:
            return True
        x0, y0, x1, y1, reach = ends
        surface = self.surface
        index = surface.tree.query_ball_point((0.5 * (x0 + x1), 0.5 * (y0 + y1)), reach,
                                              return_sorted=False)
        if not index:
            return False
        centres = surface.centres[index]
        dist = segment_square_distance(x0, y0, x1, y1, centres[:, 0], centres[:, 1],
                                       surface.half)
        return bool(np.any((dist < radius) | (dist <= 0.0)))

    @cached_property
    def obstacle_points(self) -> np.ndarray:
        """Centres (m, shape (N, 2)) of solid cells touching free space, ring included."""
        solid = self._solid
        boundary = solid & ~ndimage.binary_erosion(solid, structure=np.ones((3, 3), bool),
                                                   border_value=1)
        iy, ix = np.nonzero(boundary)
        g = self.geometry
        points = np.column_stack([g.origin_x + (ix - 0.5) * g.resolution,
                                  g.origin_y + (iy - 0.5) * g.resolution])
        points.setflags(write=False)
        return points
