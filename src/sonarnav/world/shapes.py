"""The shape-world format: small YAML files of shapes rasterised onto a truth grid.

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
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from sonarnav import detmath
from sonarnav.geometry import MAX_COORDINATE_M, MAX_GRID_CELLS, GridGeometry, Pose
from sonarnav.safeload import InputError, load_yaml, read_text
from sonarnav.world.truth import DEFAULT_RESOLUTION_M, KINDS, World, WorldError, point_xy
from sonarnav.world.truth import EDGE_TOLERANCE_M as EPS

_WORLD_KEYS = ("name", "kind", "description", "bounds", "resolution_m", "start", "goal",
               "route", "shapes")
_SHAPE_KEYS = {
    "rect": ("min", "max"),
    "circle": ("center", "radius"),
    "polygon": ("points",),
    "wall": ("from", "to", "thickness"),
}
_SHAPE_DEFAULTS = {"thickness": 0.2}
MAX_SHAPES, MAX_VERTICES = 10_000, 1_000   # per world, per polygon (and route points)
MIN_CELLS_ACROSS = 4    # the bounds must be at least this many cells wide and high
# a world name becomes part of output file names: no path separators, no leading dot
NAME_PATTERN = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]{0,79}")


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
                  and math.isfinite(v) and abs(v) <= MAX_COORDINATE_M for v in value))
    if not ok:
        raise WorldError(f"{where}: key {key!r} must be a list of "
                         f"{' or '.join(map(str, counts))} finite numbers within "
                         f"±{MAX_COORDINATE_M:g} m, got {_short(value)}")
    return [float(v) for v in value]


def _positive(where: str, key: str, value: Any) -> float:
    if (isinstance(value, bool) or not isinstance(value, int | float)
            or not math.isfinite(value) or not 0 < value <= MAX_COORDINATE_M):
        raise WorldError(f"{where}: key {key!r} must be a positive number of metres, at "
                         f"most {MAX_COORDINATE_M:g}, got {_short(value)}")
    return float(value)


def _short(value: Any, limit: int = 60) -> str:
    """``repr(value)``, cut to ``limit`` characters for an error message."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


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
    params: dict[str, Any]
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
        if not isinstance(points, list) or not 3 <= len(points) <= MAX_VERTICES:
            raise WorldError(f"{w}: key 'points' must list 3 to {MAX_VERTICES} [x, y] "
                             "vertices")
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
        doc = load_yaml(read_text(path, "world file"), str(path))
    except InputError as exc:
        raise WorldError(str(exc)) from None
    return shape_world_from_doc(doc, path)


def shape_world_from_doc(doc: Any, path: Path) -> ShapeWorld:
    """Validate the parsed YAML ``doc`` of the shape-world file ``path`` (see
    ``parse_shape_world``)."""
    if not isinstance(doc, dict):
        raise WorldError(f"{path}: a shape world must be a mapping with keys "
                         f"{', '.join(_WORLD_KEYS)}")
    where = str(path)
    _unknown_keys(where, doc, _WORLD_KEYS)
    if "bounds" not in doc:
        raise WorldError(f"{path}: missing key 'bounds' ([x_min, y_min, x_max, y_max], m)")
    x_min, y_min, x_max, y_max = _numbers(where, "bounds", doc["bounds"], 4)
    bounds = (x_min, y_min, x_max, y_max)
    if not (bounds[0] < bounds[2] and bounds[1] < bounds[3]):
        raise WorldError(f"{path}: key 'bounds' must be [x_min, y_min, x_max, y_max] with "
                         f"min < max, got {list(bounds)}")
    resolution = _positive(where, "resolution_m", doc.get("resolution_m",
                                                          DEFAULT_RESOLUTION_M))
    if min(x_max - x_min, y_max - y_min) < MIN_CELLS_ACROSS * resolution:
        raise WorldError(f"{path}: key 'resolution_m' ({resolution:g} m) must leave at least "
                         f"{MIN_CELLS_ACROSS} cells across 'bounds' {list(bounds)}")
    cells = math.ceil((x_max - x_min) / resolution) * math.ceil((y_max - y_min) / resolution)
    if cells > MAX_GRID_CELLS:
        raise WorldError(f"{path}: 'bounds' {list(bounds)} at 'resolution_m' {resolution:g} m "
                         f"make {cells:,} cells; at most {MAX_GRID_CELLS:,} are accepted")
    name = doc.get("name", re.sub(r"[^A-Za-z0-9_.+-]", "_", path.stem).lstrip(".")[:80]
                   or "world")
    if not (isinstance(name, str) and NAME_PATTERN.fullmatch(name)):
        raise WorldError(f"{path}: key 'name' must be 1-80 letters, digits, '_', '.', '+' "
                         f"or '-' (no path separators, not starting with '.'), "
                         f"got {_short(name)}")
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
            x, y = point_xy(point)
            if not (bounds[0] <= x < bounds[2] and bounds[1] <= y < bounds[3]):
                raise WorldError(f"{path}: key {label!r} ({x:g}, {y:g}) lies outside "
                                 f"'bounds' {list(bounds)}")
    route = doc.get("route") or []
    if not isinstance(route, list) or len(route) > MAX_VERTICES:
        raise WorldError(f"{path}: key 'route' must be a list of at most {MAX_VERTICES} "
                         "[x, y] waypoints (m)")
    route = tuple(tuple(_numbers(where, f"route[{i}]", p, 2)) for i, p in enumerate(route))
    shapes = doc.get("shapes") or []
    if not isinstance(shapes, list) or len(shapes) > MAX_SHAPES:
        raise WorldError(f"{path}: key 'shapes' must be a list of at most {MAX_SHAPES} "
                         "shapes")
    parsed = tuple(_parse_shape(f"{path}: shapes[{i}]", item) for i, item in enumerate(shapes))
    return ShapeWorld(name=name, kind=kind,
                      description=str(doc.get("description", "")).strip(),
                      bounds=bounds, resolution_m=resolution, start=start,
                      goal=goal, shapes=parsed, route=route)


def read_shape_world(path: str | Path) -> World:
    """Load a shape-world YAML file as a ``World`` (errors name the file and the key)."""
    return build_shape_world(parse_shape_world(path), path)


def build_shape_world(spec: ShapeWorld, path: str | Path) -> World:
    """Rasterise the shape world ``spec`` read from ``path`` (errors name the file)."""
    try:
        return spec.build()
    except ValueError as exc:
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
        mask = ((xc >= x0 - EPS) & (xc <= x1 + EPS)) & ((yc >= y0 - EPS) & (yc <= y1 + EPS))
    elif shape.kind == "circle":
        (cx, cy), r = p["center"], p["radius"]
        win = _window(geometry, cx - r, cy - r, cx + r, cy + r)
        if win is None:
            return None
        idx, xc, yc = win
        mask = (xc - cx) * (xc - cx) + (yc - cy) * (yc - cy) <= (r + EPS) * (r + EPS)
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
        length = float(detmath.hypot_array(*(b - a)))
        ux, uy = (b - a) / length
        along = (xc - a[0]) * ux + (yc - a[1]) * uy
        across = -(xc - a[0]) * uy + (yc - a[1]) * ux
        mask = ((along >= -EPS) & (along <= length + EPS)) & (np.abs(across) <= t / 2 + EPS)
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
