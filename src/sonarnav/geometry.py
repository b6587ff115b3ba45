"""Angles, sectors, poses and the grid convention shared by every module.

Conventions (REP 103), written down once:

* SI units and radians everywhere inside the library.
* ``map`` frame: x east, y north; yaw counter-clockwise from +x, wrapped to (-π, π].
* Grids are indexed ``grid[iy, ix]``; row 0 is at the **bottom** (y grows upward); the
  origin is the lower-left corner of cell (0, 0); the centre of cell ``(ix, iy)`` is
  ``origin + (i + 0.5) * resolution`` (as ``nav_msgs/OccupancyGrid``).
* Polar-histogram sector ``k`` (of ``K``) is centred on the direction ``k * α`` with
  ``α = 2π / K``; a direction θ belongs to sector ``round(θ / α) mod K``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sonarnav import detmath

TWO_PI = 2.0 * math.pi


def wrap_angle(angle):
    """Wrap an angle (rad, scalar or array) to the interval (-π, π].

    π − ((π − θ) mod 2π). A Python number takes plain float arithmetic, whose ``%`` is the
    same operation as ``numpy.mod`` (fmod, then the divisor's sign), so both paths give
    the same bits.
    """
    if isinstance(angle, float | int):
        return float(math.pi - (math.pi - angle) % TWO_PI)
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), TWO_PI)
    if np.ndim(wrapped) == 0:
        return float(wrapped)
    return wrapped


def angle_diff(a, b):
    """Signed smallest rotation from ``b`` to ``a`` (rad), in (-π, π]."""
    if isinstance(a, float | int) and isinstance(b, float | int):
        return float(math.pi - (math.pi - (a - b)) % TWO_PI)
    return wrap_angle(np.asarray(a, dtype=float) - np.asarray(b, dtype=float))


def sector_width(n_sectors: int) -> float:
    """Angular width α of one of ``n_sectors`` histogram sectors (rad)."""
    return TWO_PI / n_sectors


def sector_of(angle, n_sectors: int):
    """Index of the sector (0 … K-1) containing the direction ``angle`` (rad).

    Sector ``k`` is centred on ``k·α``, so the boundary between sectors 0 and K-1 lies at
    ``-α/2``. Works on scalars and arrays.
    """
    k = np.rint(np.mod(np.asarray(angle, dtype=float), TWO_PI) / sector_width(n_sectors))
    k = np.mod(k.astype(int), n_sectors)
    if np.ndim(k) == 0:
        return int(k)
    return k


def fractional_sector(angle: float, n_sectors: int) -> float:
    """The direction ``angle`` (rad) as a fractional sector index in [0, K): θ / α mod K
    (the thesis's θ/α of eq. 4.20; sector k is centred on k·α)."""
    return float(angle / sector_width(n_sectors)) % n_sectors


def sector_angle(k, n_sectors: int):
    """Direction (rad, in (-π, π]) of the centre of sector ``k``."""
    if isinstance(k, float | int):
        return wrap_angle(float(k) * sector_width(n_sectors))
    return wrap_angle(np.asarray(k, dtype=float) * sector_width(n_sectors))


def sector_delta(c1, c2, n_sectors: int):
    """Eq. 4.21: Δ(c1, c2), the absolute difference between two sectors, in sectors.

    Δ(c1, c2) = min{|c1 − c2|, |c1 − c2 − K|, |c1 − c2 + K|}. The thesis writes the
    wrap-around constant as s_max; it is the number of sectors K (the value that makes
    the expression the distance around the circle), which is what is used here.
    Sector indices may be fractional (θ/α in eq. 4.20). Scalars or arrays.
    """
    if isinstance(c1, float | int) and isinstance(c2, float | int):
        d = float(c1 - c2) % n_sectors
        return min(d, n_sectors - d)
    d = np.asarray(c1, dtype=float) - np.asarray(c2, dtype=float)
    d = np.mod(d, n_sectors)
    out = np.minimum(d, n_sectors - d)
    if np.ndim(out) == 0:
        return float(out)
    return out


@dataclass(frozen=True)
class Pose:
    """Planar pose in the ``map`` frame: position (m) and yaw (rad, CCW from +x)."""

    x: float
    y: float
    yaw: float = 0.0

    def __post_init__(self) -> None:
        for name in ("x", "y", "yaw"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"Pose.{name} must be a finite number, got {value!r}")
        object.__setattr__(self, "x", float(self.x))
        object.__setattr__(self, "y", float(self.y))
        object.__setattr__(self, "yaw", wrap_angle(self.yaw))

    @property
    def xy(self) -> tuple[float, float]:
        return (self.x, self.y)

    def distance_to(self, point) -> float:
        """Euclidean distance (m) to a point ``(x, y)``."""
        return detmath.hypot(point[0] - self.x, point[1] - self.y)

    def bearing_to(self, point) -> float:
        """Direction (rad, map frame) from this pose to the point ``(x, y)``."""
        return detmath.atan2(point[1] - self.y, point[0] - self.x)


MAX_COORDINATE_M = 1e5       # |x|, |y| of any map coordinate (m)
MAX_GRID_CELLS = 25_000_000  # cells of one grid: a 250 m square at 0.05 m (truth or map)


@dataclass(frozen=True)
class GridGeometry:
    """Placement of a regular grid in the ``map`` frame.

    Parameters
    ----------
    origin_x, origin_y : float
        Lower-left corner of cell (0, 0), metres.
    resolution : float
        Cell side, metres.
    width, height : int
        Number of columns (x) and rows (y); at most ``MAX_GRID_CELLS`` cells in all.
    """

    origin_x: float
    origin_y: float
    resolution: float
    width: int
    height: int

    def __post_init__(self) -> None:
        if not (math.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"grid resolution must be a positive number of metres, "
                             f"got {self.resolution!r}")
        if self.width < 1 or self.height < 1:
            raise ValueError(f"grid size must be at least 1 x 1 cells, "
                             f"got {self.width} x {self.height}")
        if self.width * self.height > MAX_GRID_CELLS:
            raise ValueError(f"a grid of {self.width} x {self.height} cells is too large: "
                             f"at most {MAX_GRID_CELLS:,} cells are accepted (a coarser "
                             "resolution or a smaller map)")
        for name in ("origin_x", "origin_y"):
            value = getattr(self, name)
            if not (math.isfinite(value) and abs(value) <= MAX_COORDINATE_M):
                raise ValueError(f"grid {name} must be a finite number of metres within "
                                 f"±{MAX_COORDINATE_M:g}, got {value!r}")

    @classmethod
    def covering(cls, x_min: float, y_min: float, x_max: float, y_max: float,
                 resolution: float) -> GridGeometry:
        """The grid of cells of side ``resolution`` covering the rectangle (m)."""
        if not all(math.isfinite(v) for v in (x_min, y_min, x_max, y_max, resolution)):
            raise ValueError(f"grid bounds and resolution must be finite numbers of metres, "
                             f"got {[x_min, y_min, x_max, y_max]} and {resolution!r}")
        width = max(1, math.ceil((x_max - x_min) / resolution - 1e-9))
        height = max(1, math.ceil((y_max - y_min) / resolution - 1e-9))
        return cls(x_min, y_min, resolution, width, height)

    @property
    def shape(self) -> tuple[int, int]:
        """``(height, width)``: the shape of an array ``grid[iy, ix]``."""
        return (self.height, self.width)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` in metres (matplotlib ``imshow`` order)."""
        return (self.origin_x, self.origin_x + self.width * self.resolution,
                self.origin_y, self.origin_y + self.height * self.resolution)

    def world_to_cell(self, x, y):
        """Cell indices ``(ix, iy)`` containing the point(s) (m); may lie outside."""
        ix = np.floor((np.asarray(x, dtype=float) - self.origin_x) / self.resolution)
        iy = np.floor((np.asarray(y, dtype=float) - self.origin_y) / self.resolution)
        if np.ndim(ix) == 0:
            return int(ix), int(iy)
        return ix.astype(int), iy.astype(int)

    def cell_to_world(self, ix, iy):
        """Centre ``(x, y)`` (m) of cell(s) ``(ix, iy)``."""
        x = self.origin_x + (np.asarray(ix, dtype=float) + 0.5) * self.resolution
        y = self.origin_y + (np.asarray(iy, dtype=float) + 0.5) * self.resolution
        if np.ndim(x) == 0:
            return float(x), float(y)
        return x, y

    def contains_cell(self, ix, iy):
        """True where ``(ix, iy)`` is a valid cell of this grid."""
        return ((np.asarray(ix) >= 0) & (np.asarray(ix) < self.width)
                & (np.asarray(iy) >= 0) & (np.asarray(iy) < self.height))

    def contains_point(self, x, y):
        """True where the point (m) lies inside the grid's rectangle."""
        x_min, x_max, y_min, y_max = self.extent
        return ((np.asarray(x) >= x_min) & (np.asarray(x) < x_max)
                & (np.asarray(y) >= y_min) & (np.asarray(y) < y_max))
