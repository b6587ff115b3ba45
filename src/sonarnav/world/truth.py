"""Ground-truth worlds: a fine occupancy grid, its clearance field and collision queries.

A ``World`` is what the simulated sonars see and what collisions are judged against. It
is a boolean grid ``occupied[iy, ix]`` (row 0 at the bottom, ``geometry`` module) on a
fine truth grid (0.05 m for the built-in worlds); **everything outside the map is solid**.

Derived data, each built once on first use:

* *clearance*: the distance (m) from a point to the nearest obstacle surface, where every
  occupied cell is a solid square and a solid ring surrounds the map. It comes from the
  Euclidean feature transform (``scipy.ndimage.distance_transform_edt``): the nearest
  obstacle cell of each cell and of its eight neighbours are the candidates, and the exact
  point-to-square distance to each is taken (agrees with a brute-force search to well
  under a millimetre in practice; it is 0 inside obstacles and outside the map);
* *obstacle points*: centres of occupied cells that touch free space (8-neighbourhood),
  including the ring of solid cells just outside the map, so the sonars see the borders;
  ``obstacle_tree`` is a ``scipy.spatial.cKDTree`` over them.

Shape worlds (YAML files of rectangles, circles, polygons and walls) are read by
``sonarnav.world.shapes``.
"""


from __future__ import annotations

import math
from functools import cached_property

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from sonarnav.geometry import GridGeometry, Pose

KINDS = ("scenario", "course", "demo", "map")
DEFAULT_RESOLUTION_M = 0.05
EDGE_TOLERANCE_M = 1e-9
_NEIGHBOURS = np.array([(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1)])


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
    def _features(self) -> np.ndarray:
        """Index ``[2, iy, ix]`` (int32) of the nearest solid cell of the padded grid."""
        _, indices = ndimage.distance_transform_edt(~self._solid, return_indices=True)
        return indices.astype(np.int32)

    def clearance(self, x, y):
        """Distance (m) from the point(s) to the nearest obstacle surface.

        Parameters
        ----------
        x, y : float or array_like
            Point coordinates (m), broadcast together.

        Returns
        -------
        float or ndarray
            0 inside obstacles and outside the map.
        """
        xs, ys = np.broadcast_arrays(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
        g = self.geometry
        inside = g.contains_point(xs, ys)
        px = np.where(inside, xs, g.origin_x).ravel()
        py = np.where(inside, ys, g.origin_y).ravel()
        # Cell indices in the padded grid (the ring adds 1); neighbours stay in range.
        ix = np.floor((px - g.origin_x) / g.resolution).astype(np.int64) + 1
        iy = np.floor((py - g.origin_y) / g.resolution).astype(np.int64) + 1
        ix = np.clip(ix, 1, g.width)
        iy = np.clip(iy, 1, g.height)
        ny = iy[:, None] + _NEIGHBOURS[None, :, 0]
        nx = ix[:, None] + _NEIGHBOURS[None, :, 1]
        dist = self._square_distance(px[:, None], py[:, None], ny, nx).min(axis=1)
        dist = dist.reshape(xs.shape)
        dist = np.where(inside, dist, 0.0)
        if dist.ndim == 0:
            return float(dist)
        return dist

    def _square_distance(self, px, py, ny, nx):
        """Distance (m) from points to the nearest solid squares of padded cells (ny, nx)."""
        g = self.geometry
        fy = self._features[0][ny, nx]
        fx = self._features[1][ny, nx]
        half = 0.5 * g.resolution
        dx = np.maximum(np.abs(px - (g.origin_x + (fx - 0.5) * g.resolution)) - half, 0.0)
        dy = np.maximum(np.abs(py - (g.origin_y + (fy - 0.5) * g.resolution)) - half, 0.0)
        return np.hypot(dx, dy)

    @cached_property
    def clearance_field(self) -> np.ndarray:
        """Clearance (m, float32 ``[iy, ix]``) of every cell centre; 0 in obstacles.

        Equal to ``clearance`` at the cell centres (same candidates), computed as nine
        whole-grid passes, one per neighbour offset.
        """
        g = self.geometry
        xc, yc = g.cell_to_world(np.arange(g.width), np.arange(g.height))
        iy, ix = np.arange(1, g.height + 1)[:, None], np.arange(1, g.width + 1)[None, :]
        field_m = np.full(g.shape, np.inf)
        for dy, dx in _NEIGHBOURS:
            np.minimum(field_m, self._square_distance(xc[None, :], yc[:, None],
                                                      iy + dy, ix + dx), out=field_m)
        field_m = field_m.astype(np.float32)
        field_m.setflags(write=False)
        return field_m

    def collides(self, p0, p1, radius: float) -> bool:
        """True if a disc of ``radius`` (m) moved along p0 → p1 touches an obstacle.

        The segment is sampled every half cell or closer, endpoints included, so a wall
        one cell thick is never jumped; between samples the swept disc is covered to
        within ``s² / (8 r)`` (< 1 mm for s = 0.025 m, r = 0.27 m). Touching means a
        clearance below ``radius`` (or, for ``radius`` 0, a sample in or on an obstacle).
        ``p0``, ``p1`` are ``Pose`` or ``(x, y)``.
        """
        if not (math.isfinite(radius) and radius >= 0):
            raise ValueError(f"collides: radius must be a finite number >= 0 m, "
                             f"got {radius!r}")
        x0, y0 = point_xy(p0)
        x1, y1 = point_xy(p1)
        n = max(1, math.ceil(math.hypot(x1 - x0, y1 - y0) / (0.5 * self.geometry.resolution)))
        t = np.linspace(0.0, 1.0, n + 1)
        clear = self.clearance(x0 + t * (x1 - x0), y0 + t * (y1 - y0))
        return bool(np.any((clear < radius) | (clear <= 0.0)))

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

    @cached_property
    def obstacle_tree(self) -> cKDTree:
        """``cKDTree`` over ``obstacle_points`` (built on first use, then cached)."""
        return cKDTree(self.obstacle_points)
