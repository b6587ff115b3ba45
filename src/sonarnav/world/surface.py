"""Closed axis-aligned solid squares and exact distances to them: the ``Surface`` of a
world (the solid cells that face free space, with a tree over their centres) and the
distance from a segment to squares, which the exact clearance, swept-collision and sonar
queries are built on."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy import ndimage
from scipy.spatial import cKDTree

from sonarnav import detmath
from sonarnav.geometry import GridGeometry


class Surface:
    """Closed axis-aligned solid squares, indexed for exact distance queries.

    For a ``World`` (its ``surface``) these are the solid cells, ring included, that have
    a free edge neighbour; the interior of the obstacles is not listed, so ``solid_at``
    tells whether a point lies inside the solid at all.

    Parameters
    ----------
    centres : array_like, shape (N, 2)
        Square centres (m), ``map`` frame.
    half : float
        Half the side of every square (m), >= 0; 0 makes the squares points.
    geometry : GridGeometry, optional
        With ``occupied``: the grid the squares come from. Without it nothing is solid
        but the squares themselves, and ``solid_at`` is always False.
    occupied : ndarray of bool, shape (height, width), optional
        ``occupied[iy, ix]`` of that grid.
    tree : scipy.spatial.cKDTree, optional
        A tree over exactly ``centres`` (built if not given).
    """

    def __init__(self, centres, half: float, *, geometry: GridGeometry | None = None,
                 occupied: np.ndarray | None = None, tree: cKDTree | None = None) -> None:
        points = np.array(centres, dtype=float).reshape(-1, 2)
        if not (math.isfinite(half) and half >= 0):
            raise ValueError(f"Surface: half must be a finite number >= 0 m, got {half!r}")
        if (geometry is None) != (occupied is None):
            raise ValueError("Surface: give geometry and occupied together, or neither")
        points.setflags(write=False)
        self.centres = points
        self.half = float(half)
        self.geometry = geometry
        self.occupied = occupied
        self.tree = tree if tree is not None else cKDTree(points)
        # (x_min, x_max, y_min, y_max, resolution, width, height) for fast scalar checks
        self._grid: tuple[float, float, float, float, float, int, int] | None = \
            None if geometry is None else (
            *geometry.extent, geometry.resolution, geometry.width, geometry.height)

    def __len__(self) -> int:
        return len(self.centres)

    @cached_property
    def xs(self) -> list[float]:
        """x of the centres (m) as a Python list (fast scalar loops)."""
        return self.centres[:, 0].tolist()

    @cached_property
    def ys(self) -> list[float]:
        """y of the centres (m) as a Python list (fast scalar loops)."""
        return self.centres[:, 1].tolist()

    @cached_property
    def buckets(self) -> Buckets:
        """The centres sorted into square buckets, for the compiled kernels."""
        return Buckets.of(self.centres)

    def solid_at(self, x: float, y: float, tolerance: float = 0.0) -> bool:
        """True if the point (m) lies outside the map or in an occupied cell.

        The cell of a point is the one ``GridGeometry.world_to_cell`` gives (a point on
        the edge between two cells belongs to the one above / to the right). With a
        ``tolerance`` (m, much less than a cell), also True within that distance of the
        outside of the map or of an occupied cell. Always False for squares without a
        grid.
        """
        occupied = self.occupied
        if self._grid is None or occupied is None:
            return False
        x_min, x_max, y_min, y_max, res, width, height = self._grid
        if not (x_min + tolerance <= x < x_max - tolerance
                and y_min + tolerance <= y < y_max - tolerance):
            return True
        fx = (x - x_min) / res
        fy = (y - y_min) / res
        ix = min(int(fx), width - 1)
        iy = min(int(fy), height - 1)
        if occupied[iy, ix]:
            return True
        if tolerance <= 0.0:
            return False
        near = tolerance / res
        steps_x = [0] + [d for d, close in ((-1, fx - ix < near), (1, ix + 1 - fx < near))
                         if close and 0 <= ix + d < width]
        steps_y = [0] + [d for d, close in ((-1, fy - iy < near), (1, iy + 1 - fy < near))
                         if close and 0 <= iy + d < height]
        return any(occupied[iy + dy, ix + dx] for dy in steps_y for dx in steps_x)


BUCKET_M = 0.5   # side of a bucket of ``Buckets`` (m): a few cells of the truth grid


@dataclass(frozen=True, eq=False)
class Buckets:
    """Points sorted into a uniform grid of square buckets: the spatial index the compiled
    kernels walk (a k-d tree cannot be used from them), with ``bound[by, bx]``, an upper
    bound (m) on the distance from any point of a bucket to the nearest point.

    Bucket ``(bx, by)`` holds the points with ``floor((x − x0) / size) = bx`` and
    ``floor((y − y0) / size) = by``; its points are ``xs[start[b]:start[b + 1]]`` (and
    ``ys``) with ``b = by·nx + bx``. Every point of a box ``[xa, xb] × [ya, yb]`` lies in
    the buckets ``floor((xa − x0) / size) … floor((xb − x0) / size)`` (and likewise in
    y): rounding is monotone, so no point is ever missed.
    """

    x0: float
    y0: float
    size: float
    nx: int
    ny: int
    start: np.ndarray   # int64 (nx·ny + 1,)
    xs: np.ndarray      # float64, the points' x (m), bucket by bucket
    ys: np.ndarray      # float64, the points' y (m)
    bound: np.ndarray   # float64 (ny, nx): see ``of``

    @cached_property
    def params(self) -> np.ndarray:
        """``(x0, y0, size, nx, ny)`` as one float64 array, as the kernels take them."""
        return np.array([self.x0, self.y0, self.size, self.nx, self.ny], dtype=float)

    @classmethod
    def of(cls, points: np.ndarray, size: float = BUCKET_M) -> Buckets:
        """Buckets of side ``size`` (m) over the ``(N, 2)`` points (m)."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(points) == 0:
            empty = np.empty(0)
            return cls(0.0, 0.0, size, 1, 1, np.zeros(2, dtype=np.int64), empty, empty,
                       np.full((1, 1), np.inf))
        x0, y0 = float(points[:, 0].min()), float(points[:, 1].min())
        bx = np.floor((points[:, 0] - x0) / size).astype(np.int64)
        by = np.floor((points[:, 1] - y0) / size).astype(np.int64)
        nx, ny = int(bx.max()) + 1, int(by.max()) + 1
        key = by * nx + bx
        order = np.argsort(key, kind="stable")
        start = np.zeros(nx * ny + 1, dtype=np.int64)
        np.cumsum(np.bincount(key, minlength=nx * ny), out=start[1:])
        xs = np.ascontiguousarray(points[order, 0])
        ys = np.ascontiguousarray(points[order, 1])
        # A point in bucket b lies within size·√2/2 of b's centre, the nearest non-empty
        # bucket's centre lies D·size from it (D from a distance transform over buckets),
        # and its points within size·√2/2 of that: bound = (D + √2)·size (m) caps the
        # distance from anywhere in b to the nearest point.
        empty = (np.diff(start) == 0).reshape(ny, nx)
        bound = (ndimage.distance_transform_edt(empty) + math.sqrt(2.0)) * size
        for array in (start, xs, ys, bound):
            array.setflags(write=False)
        return cls(x0, y0, float(size), nx, ny, start, xs, ys, bound)


def segment_square_distance(ax: float, ay: float, bx: float, by: float, cx, cy,
                            half: float) -> np.ndarray:
    """Distance (m) from the segment a → b to closed axis-aligned squares.

    Parameters
    ----------
    ax, ay, bx, by : float
        Segment ends (m).
    cx, cy : ndarray, shape (N,)
        Square centres (m).
    half : float
        Half side (m) of the squares.

    Returns
    -------
    ndarray, shape (N,)
        0 where the segment meets a square; otherwise the least of the distances from the
        segment's ends to the square and from the square's corners to the segment (two
        disjoint convex polygons are closest at a vertex of one of them).
    """
    cx = np.asarray(cx, dtype=float)
    cy = np.asarray(cy, dtype=float)
    vx, vy = bx - ax, by - ay
    # Liang–Barsky: the parameter interval [t_lo, t_hi] of the segment inside each square
    t_lo = np.zeros(cx.shape)
    t_hi = np.ones(cx.shape)
    for a, v, c in ((ax, vx, cx), (ay, vy, cy)):
        if v != 0.0:
            ta = (c - half - a) / v
            tb = (c + half - a) / v
            t_lo = np.maximum(t_lo, np.minimum(ta, tb))
            t_hi = np.minimum(t_hi, np.maximum(ta, tb))
        else:
            t_hi = np.where(np.abs(a - c) > half, -1.0, t_hi)
    hit = t_lo <= t_hi
    dist = np.minimum(
        detmath.hypot_array(np.maximum(np.abs(ax - cx) - half, 0.0),
                            np.maximum(np.abs(ay - cy) - half, 0.0)),
        detmath.hypot_array(np.maximum(np.abs(bx - cx) - half, 0.0),
                            np.maximum(np.abs(by - cy) - half, 0.0)))
    vv = vx * vx + vy * vy
    for sx in (-half, half):
        for sy in (-half, half):
            qx = cx + sx - ax
            qy = cy + sy - ay
            t = np.clip((qx * vx + qy * vy) / vv, 0.0, 1.0) if vv > 0 else 0.0
            np.minimum(dist, detmath.hypot_array(qx - t * vx, qy - t * vy), out=dist)
    dist[hit] = 0.0
    return dist
