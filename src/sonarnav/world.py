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

Shape worlds are small YAML files::

    kind: scenario                  # scenario | course | demo | map (default map)
    description: A short wall across the path.
    name: my-world                  # optional, default the file stem
    bounds: [0, 0, 12, 16]          # x_min, y_min, x_max, y_max (m)
    resolution_m: 0.05              # optional, default 0.05
    start: [6, 2, 90]               # x, y (m), yaw (deg, optional); optional
    goal: [6, 14]                   # x, y (m); optional
    route: [[6, 8], [6, 14]]        # survey waypoints (m); optional
    shapes:                         # painted in order
      - {type: rect, min: [1, 1], max: [2, 3]}
      - {type: circle, center: [5, 5], radius: 0.5}
      - {type: polygon, points: [[7, 7], [9, 7], [8, 9]]}
      - {type: wall, from: [4, 8], to: [8, 8], thickness: 0.2}   # thickness default 0.2
      - {type: rect, min: [4, 7.8], max: [5.5, 8.2], solid: false}   # carve a doorway

The start yaw is the one angle given in degrees (an edge value, converted on reading).
A cell is covered by a shape when its *centre* lies inside it (rect, circle and wall
include their edges, 1e-9 m tolerance; a polygon uses the even-odd rule); ``solid: false``
carves free space instead. A wall is the rectangle of the given thickness around the
segment, with flat ends at its two endpoints. Unknown keys are rejected.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy import ndimage
from scipy.spatial import cKDTree

from sonarnav.geometry import GridGeometry, Pose

KINDS = ("scenario", "course", "demo", "map")
DEFAULT_RESOLUTION_M = 0.05
_EPS = 1e-9
_NEIGHBOURS = np.array([(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1)])


class WorldError(ValueError):
    """A world or map that cannot be built or read; the message names the file and key."""


def _xy(point) -> tuple[float, float]:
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
            x, y = _xy(point)
            if not geometry.contains_point(x, y):
                raise WorldError(f"world {name!r}: {label} ({x:g}, {y:g}) lies outside the "
                                 f"bounds {self.bounds}")
            if self.occupied[geometry.world_to_cell(x, y)[::-1]]:
                raise WorldError(f"world {name!r}: {label} ({x:g}, {y:g}) is inside an "
                                 f"obstacle")

    @classmethod
    def from_occupancy(cls, occupied, geometry: GridGeometry, *, name: str = "map",
                       kind: str = "map", start: Pose | None = None,
                       goal: tuple[float, float] | None = None,
                       description: str = "", route=()) -> World:
        """A world from a boolean grid ``occupied[iy, ix]`` (see the class)."""
        return cls(occupied, geometry, name=name, kind=kind, start=start, goal=goal,
                   description=description, route=route)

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
        x0, y0 = _xy(p0)
        x1, y1 = _xy(p1)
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


# --------------------------------------------------------------------------- shape worlds

_WORLD_KEYS = ("name", "kind", "description", "bounds", "resolution_m", "start", "goal",
               "route", "shapes")
_SHAPE_KEYS = {
    "rect": ("min", "max"),
    "circle": ("center", "radius"),
    "polygon": ("points",),
    "wall": ("from", "to", "thickness"),
}
_SHAPE_DEFAULTS = {"thickness": 0.2}


def _unknown_keys(where: str, keys, accepted) -> None:
    for key in keys:
        if key not in accepted:
            close = difflib.get_close_matches(str(key), accepted, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise WorldError(f"{where}: unknown key {key!r} (accepted: "
                             f"{', '.join(accepted)}){hint}")


def _numbers(where: str, key: str, value: Any, count: int | tuple[int, ...]) -> list[float]:
    counts = (count,) if isinstance(count, int) else count
    ok = (isinstance(value, list | tuple) and len(value) in counts
          and all(isinstance(v, int | float) and not isinstance(v, bool)
                  and math.isfinite(v) for v in value))
    if not ok:
        raise WorldError(f"{where}: key {key!r} must be a list of "
                         f"{' or '.join(map(str, counts))} numbers, got {value!r}")
    return [float(v) for v in value]


def _positive(where: str, key: str, value: Any) -> float:
    if (isinstance(value, bool) or not isinstance(value, int | float)
            or not math.isfinite(value) or value <= 0):
        raise WorldError(f"{where}: key {key!r} must be a positive number (m), got {value!r}")
    return float(value)


@dataclass(frozen=True)
class Shape:
    """One painted shape: ``kind`` in ``_SHAPE_KEYS``, parameters (m), solid or carved."""

    kind: str
    params: dict[str, Any]
    solid: bool = True


@dataclass(frozen=True)
class ShapeWorld:
    """A parsed shape-world YAML file (see the module docstring); ``build()`` rasterises."""

    name: str
    kind: str
    description: str
    bounds: tuple[float, float, float, float]
    resolution_m: float
    start: Pose | None
    goal: tuple[float, float] | None
    shapes: tuple[Shape, ...] = field(default=())
    route: tuple[tuple[float, float], ...] = field(default=())

    @property
    def size_m(self) -> tuple[float, float]:
        """``(width, height)`` of the bounds (m)."""
        return (self.bounds[2] - self.bounds[0], self.bounds[3] - self.bounds[1])

    def geometry(self) -> GridGeometry:
        """The truth grid covering ``bounds`` at ``resolution_m``."""
        return GridGeometry.covering(*self.bounds, self.resolution_m)

    def build(self) -> World:
        """Rasterise the shapes onto the truth grid and make the ``World``."""
        geometry = self.geometry()
        return World(rasterise(self.shapes, geometry), geometry, name=self.name,
                     kind=self.kind, start=self.start, goal=self.goal,
                     description=self.description, route=self.route)


def _parse_shape(where: str, item: Any) -> Shape:
    if not isinstance(item, dict) or item.get("type") not in _SHAPE_KEYS:
        kind = item.get("type") if isinstance(item, dict) else item
        raise WorldError(f"{where}: 'type' must be one of {', '.join(_SHAPE_KEYS)}, "
                         f"got {kind!r}")
    kind = item["type"]
    accepted = ("type", *_SHAPE_KEYS[kind], "solid")
    _unknown_keys(f"{where} ({kind})", item, accepted)
    values = {k: item.get(k, _SHAPE_DEFAULTS.get(k)) for k in _SHAPE_KEYS[kind]}
    missing = [k for k, v in values.items() if v is None]
    if missing:
        raise WorldError(f"{where} ({kind}): missing key(s) {', '.join(missing)}")
    solid = item.get("solid", True)
    if not isinstance(solid, bool):
        raise WorldError(f"{where} ({kind}): key 'solid' must be true or false, got {solid!r}")
    w = f"{where} ({kind})"
    if kind == "rect":
        lo, hi = _numbers(w, "min", values["min"], 2), _numbers(w, "max", values["max"], 2)
        if not (lo[0] < hi[0] and lo[1] < hi[1]):
            raise WorldError(f"{w}: 'min' {lo} must be below and left of 'max' {hi}")
        params = {"min": lo, "max": hi}
    elif kind == "circle":
        params = {"center": _numbers(w, "center", values["center"], 2),
                  "radius": _positive(w, "radius", values["radius"])}
    elif kind == "polygon":
        points = values["points"]
        if not isinstance(points, list) or len(points) < 3:
            raise WorldError(f"{w}: key 'points' must list at least 3 [x, y] vertices")
        params = {"points": [_numbers(w, "points", p, 2) for p in points]}
    else:
        a, b = _numbers(w, "from", values["from"], 2), _numbers(w, "to", values["to"], 2)
        if a == b:
            raise WorldError(f"{w}: 'from' and 'to' must differ, both are {a}")
        params = {"from": a, "to": b, "thickness": _positive(w, "thickness",
                                                              values["thickness"])}
    return Shape(kind, params, solid)


def parse_shape_world(path: str | Path) -> ShapeWorld:
    """Read and validate a shape-world YAML file without rasterising it.

    Raises
    ------
    WorldError
        Missing file, invalid YAML, unknown or missing keys, malformed values, or a start
        or goal outside the bounds; the message names the file and the key.
    """
    path = Path(path)
    if not path.is_file():
        raise WorldError(f"{path}: world file not found")
    try:
        doc = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise WorldError(f"{path}: invalid YAML ({exc})") from exc
    if not isinstance(doc, dict):
        raise WorldError(f"{path}: a shape world must be a mapping with keys "
                         f"{', '.join(_WORLD_KEYS)}")
    where = str(path)
    _unknown_keys(where, doc, _WORLD_KEYS)
    if "bounds" not in doc:
        raise WorldError(f"{path}: missing key 'bounds' ([x_min, y_min, x_max, y_max], m)")
    bounds = _numbers(where, "bounds", doc["bounds"], 4)
    if not (bounds[0] < bounds[2] and bounds[1] < bounds[3]):
        raise WorldError(f"{path}: key 'bounds' must be [x_min, y_min, x_max, y_max] with "
                         f"min < max, got {bounds}")
    resolution = _positive(where, "resolution_m", doc.get("resolution_m",
                                                          DEFAULT_RESOLUTION_M))
    kind = doc.get("kind", "map")
    if kind not in KINDS:
        raise WorldError(f"{path}: key 'kind' must be one of {', '.join(KINDS)}, got {kind!r}")
    start = goal = None
    if doc.get("start") is not None:
        s = _numbers(where, "start", doc["start"], (2, 3))
        start = Pose(s[0], s[1], math.radians(s[2]) if len(s) == 3 else 0.0)
    if doc.get("goal") is not None:
        gx, gy = _numbers(where, "goal", doc["goal"], 2)
        goal = (gx, gy)
    for label, point in (("start", start), ("goal", goal)):
        if point is not None:
            x, y = _xy(point)
            if not (bounds[0] <= x < bounds[2] and bounds[1] <= y < bounds[3]):
                raise WorldError(f"{path}: key {label!r} ({x:g}, {y:g}) lies outside "
                                 f"'bounds' {bounds}")
    route = doc.get("route") or []
    if not isinstance(route, list):
        raise WorldError(f"{path}: key 'route' must be a list of [x, y] waypoints (m)")
    route = tuple(tuple(_numbers(where, f"route[{i}]", p, 2)) for i, p in enumerate(route))
    shapes = doc.get("shapes") or []
    if not isinstance(shapes, list):
        raise WorldError(f"{path}: key 'shapes' must be a list of shapes")
    parsed = tuple(_parse_shape(f"{path}: shapes[{i}]", item) for i, item in enumerate(shapes))
    return ShapeWorld(name=str(doc.get("name", path.stem)), kind=kind,
                      description=str(doc.get("description", "")).strip(),
                      bounds=tuple(bounds), resolution_m=resolution, start=start,
                      goal=goal, shapes=parsed, route=route)


def read_shape_world(path: str | Path) -> World:
    """Load a shape-world YAML file as a ``World`` (errors name the file and the key)."""
    spec = parse_shape_world(path)
    try:
        return spec.build()
    except WorldError as exc:
        raise WorldError(f"{path}: {exc}") from exc


def _window(geometry: GridGeometry, x_lo: float, y_lo: float, x_hi: float, y_hi: float):
    """Index slices and cell-centre coordinates of the cells overlapping a box (m)."""
    g = geometry
    ix0 = max(0, math.floor((x_lo - g.origin_x) / g.resolution))
    iy0 = max(0, math.floor((y_lo - g.origin_y) / g.resolution))
    ix1 = min(g.width, math.ceil((x_hi - g.origin_x) / g.resolution) + 1)
    iy1 = min(g.height, math.ceil((y_hi - g.origin_y) / g.resolution) + 1)
    if ix0 >= ix1 or iy0 >= iy1:
        return None
    xc, yc = g.cell_to_world(np.arange(ix0, ix1), np.arange(iy0, iy1))
    return (slice(iy0, iy1), slice(ix0, ix1)), xc[None, :], yc[:, None]


def shape_mask(shape: Shape, geometry: GridGeometry):
    """Cells whose centres lie in ``shape``: ``(index slices, bool mask)`` or None.

    The mask covers only the shape's bounding box (``grid[slices][mask]``).
    """
    p = shape.params
    if shape.kind == "rect":
        (x0, y0), (x1, y1) = p["min"], p["max"]
        win = _window(geometry, x0, y0, x1, y1)
        if win is None:
            return None
        idx, xc, yc = win
        mask = ((xc >= x0 - _EPS) & (xc <= x1 + _EPS)) & ((yc >= y0 - _EPS) & (yc <= y1 + _EPS))
    elif shape.kind == "circle":
        (cx, cy), r = p["center"], p["radius"]
        win = _window(geometry, cx - r, cy - r, cx + r, cy + r)
        if win is None:
            return None
        idx, xc, yc = win
        mask = (xc - cx) ** 2 + (yc - cy) ** 2 <= (r + _EPS) ** 2
    elif shape.kind == "polygon":
        pts = np.asarray(p["points"])
        win = _window(geometry, *pts.min(axis=0), *pts.max(axis=0))
        if win is None:
            return None
        idx, xc, yc = win
        mask = np.zeros((yc.shape[0], xc.shape[1]), dtype=bool)
        for (xa, ya), (xb, yb) in zip(pts, np.roll(pts, -1, axis=0), strict=True):
            if ya == yb:
                continue
            crosses = (ya > yc) != (yb > yc)
            x_at = xa + (yc - ya) * (xb - xa) / (yb - ya)
            mask ^= crosses & (xc < x_at)
    else:
        a, b, t = np.asarray(p["from"]), np.asarray(p["to"]), p["thickness"]
        lo, hi = np.minimum(a, b) - t / 2, np.maximum(a, b) + t / 2
        win = _window(geometry, lo[0], lo[1], hi[0], hi[1])
        if win is None:
            return None
        idx, xc, yc = win
        length = float(np.hypot(*(b - a)))
        ux, uy = (b - a) / length
        along = (xc - a[0]) * ux + (yc - a[1]) * uy
        across = -(xc - a[0]) * uy + (yc - a[1]) * ux
        mask = ((along >= -_EPS) & (along <= length + _EPS)) & (np.abs(across) <= t / 2 + _EPS)
    return idx, mask


def rasterise(shapes, geometry: GridGeometry) -> np.ndarray:
    """Paint ``shapes`` in order onto an empty grid: bool ``[iy, ix]`` of ``geometry``."""
    grid = np.zeros(geometry.shape, dtype=bool)
    for shape in shapes:
        found = shape_mask(shape, geometry)
        if found is None:
            continue
        idx, mask = found
        grid[idx][mask] = shape.solid
    return grid
