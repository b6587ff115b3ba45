"""Generated indoor worlds: offices, corridor networks and clutter fields.

Like the BARN generator, each family draws a world from a ``numpy.random.Generator``
(the only source of randomness, so a seed gives the same grid, bit for bit) on a truth
grid of ``RESOLUTION_M`` cells with the origin at (0, 0). Everything outside the map is
solid (the ``World`` convention); offices and clutter fields are walled in as well.

* ``office``: a main corridor across the building, sometimes a second one off it (a
  T-junction ending at the outside wall: a dead end), rooms on both sides. Every room has
  one door (``DOOR_WIDTH_M``), on a corridor or, for some, only into the neighbouring
  room; some rooms get a second door into their neighbour; rooms with one door are dead
  ends. Walls are ``WALL_THICKNESS_M`` thick; a few furniture blocks stand in the rooms.
* ``corridor``: corridors carved out of solid rock along a random spanning tree of a
  lattice (long runs, turns, T-junctions, dead ends at the leaves, sometimes one loop),
  with side rooms behind a thin wall and one door each.
* ``clutter``: a walled hall filled with posts and chair or table legs
  (``LEG_DIAMETER_M``), and boxes.

Every obstacle a generator adds after the walls (furniture, clutter) is kept only if it
does not split the space the vehicle fits in (``passable``) into more pieces, so the
gaps that remain are wider than the vehicle plus a margin, and every room stays
reachable through its door.

All lengths are metres; geometry is snapped to whole cells, so a door is a whole number
of cells wide.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import partial
from itertools import pairwise

import numpy as np
from scipy import ndimage

from sonarnav import detmath
from sonarnav.geometry import GridGeometry
from sonarnav.world.truth import World

FAMILIES = ("office", "corridor", "clutter")
RESOLUTION_M = 0.05
DOOR_WIDTH_M = (0.9, 1.5)          # clear width of a door (m)
WALL_THICKNESS_M = (0.1, 0.2)      # inner walls of one world (m)
LEG_DIAMETER_M = (0.05, 0.15)      # posts, chair and table legs (m)
CORRIDOR_WIDTH_M = (1.4, 2.0)      # clear width of a corridor (m)
JAMB_M = 0.3                       # least wall between a door and a room corner (m)
DOOR_KEEPOUT_M = 1.0               # furniture keeps this far from a door (m)
CLEARANCE_MARGIN_M = 0.05          # gaps kept open are 2·(vehicle radius + this) wide (m)


# --------------------------------------------------------------------------- passable space

def passable(occupied: np.ndarray, resolution_m: float, radius_m: float) -> np.ndarray:
    """Cells whose centre lies more than ``radius_m`` from every solid cell.

    Parameters
    ----------
    occupied : ndarray of bool, shape (H, W)
        ``occupied[iy, ix]``; everything outside is solid.
    resolution_m : float
        Cell side (m).
    radius_m : float
        Disc radius (m).

    Returns
    -------
    ndarray of bool, shape (H, W)
        The distance between cell centres, less half a cell diagonal (a lower bound on
        the distance from a centre to the nearest solid square), exceeds ``radius_m``.
    """
    padded = np.pad(occupied, 1, constant_values=True)
    centre_m = ndimage.distance_transform_edt(~padded)[1:-1, 1:-1] * resolution_m
    return np.asarray(centre_m - resolution_m / math.sqrt(2.0) > radius_m)


def n_pieces(mask: np.ndarray) -> int:
    """Number of 8-connected components of ``mask``."""
    return int(ndimage.label(mask, structure=np.ones((3, 3), dtype=bool))[1])


class Canvas:
    """A truth grid being drawn, in whole cells of ``resolution_m`` (origin (0, 0)).

    Parameters
    ----------
    width_m, height_m : float
        Size of the map (m), rounded to whole cells.
    solid : bool
        What every cell starts as (True: carve free space out of rock).
    radius_m : float
        Vehicle radius (m); ``try_add`` keeps gaps of 2·(radius_m + ``CLEARANCE_MARGIN_M``).
    """

    def __init__(self, width_m: float, height_m: float, *, solid: bool, radius_m: float,
                 resolution_m: float = RESOLUTION_M):
        self.res = resolution_m
        self.occupied = np.full((self.cells(height_m), self.cells(width_m)), solid, dtype=bool)
        self.keep_radius_m = radius_m + CLEARANCE_MARGIN_M
        self._pieces: int | None = None

    def cells(self, length_m: float) -> int:
        """``length_m`` (m) in whole cells."""
        return round(length_m / self.res)

    def rect(self, x0: float, y0: float, x1: float, y1: float, solid: bool = True) -> None:
        """Set the cells of the rectangle [x0, x1] × [y0, y1] (m, snapped to cell edges)."""
        self.occupied[self.cells(y0):self.cells(y1), self.cells(x0):self.cells(x1)] = solid

    def disc(self, x: float, y: float, diameter_m: float) -> None:
        """Make solid the cells whose centre lies within the disc (m), at least the one
        containing its centre."""
        h, w = self.occupied.shape
        r = diameter_m / 2
        x0, x1 = max(0, int((x - r) / self.res)), min(w, int((x + r) / self.res) + 1)
        y0, y1 = max(0, int((y - r) / self.res)), min(h, int((y + r) / self.res) + 1)
        iy, ix = np.ogrid[y0:y1, x0:x1]
        self.occupied[y0:y1, x0:x1] |= \
            detmath.hypot_array((ix + 0.5) * self.res - x, (iy + 0.5) * self.res - y) <= r
        self.occupied[min(int(y / self.res), h - 1), min(int(x / self.res), w - 1)] = True

    def try_add(self, draw: Callable[[Canvas], None]) -> bool:
        """Apply ``draw`` (solid shapes only); undo it and return False if it split the
        passable space (``passable`` for the vehicle radius plus the margin) into more
        pieces than before."""
        before = self.occupied.copy()
        if self._pieces is None:
            self._pieces = n_pieces(passable(before, self.res, self.keep_radius_m))
        draw(self)
        pieces = n_pieces(passable(self.occupied, self.res, self.keep_radius_m))
        if pieces > self._pieces:
            self.occupied = before
            return False
        self._pieces = pieces
        return True

    def world(self, name: str, description: str) -> World:
        """The drawing as a ``World`` (kind ``map``)."""
        h, w = self.occupied.shape
        return World(self.occupied, GridGeometry(0.0, 0.0, self.res, w, h), name=name,
                     kind="map", description=description)


def _door_width(rng: np.random.Generator, res: float) -> float:
    """A door's clear width (m): a whole number of cells in ``DOOR_WIDTH_M``."""
    lo, hi = (math.ceil(DOOR_WIDTH_M[0] / res - 1e-9), math.floor(DOOR_WIDTH_M[1] / res + 1e-9))
    return int(rng.integers(lo, hi + 1)) * res


def _door_along(rng: np.random.Generator, lo: float, hi: float, width: float) -> float:
    """Start (m) of a door of ``width`` on a wall from ``lo`` to ``hi`` (m), at least
    ``JAMB_M`` from either end."""
    return float(rng.uniform(lo + JAMB_M, max(lo + JAMB_M, hi - JAMB_M - width)))


def _split(rng: np.random.Generator, lo: float, hi: float, size: tuple[float, float],
           wall: float) -> list[tuple[float, float]]:
    """Cut [lo, hi] (m) into rooms of width in ``size`` (m), separated by walls of
    thickness ``wall`` (m); a room that would leave less than the smallest room behind
    takes the rest, and a span shorter than the smallest room is one room."""
    rooms: list[tuple[float, float]] = []
    start = lo
    while hi - start >= size[0]:
        width = float(rng.uniform(*size))
        if hi - start - width < size[0] + wall:
            width = hi - start
        rooms.append((start, start + width))
        start += width + wall
    if not rooms:
        rooms.append((lo, hi))
    return rooms


# --------------------------------------------------------------------------- office

def office(rng: np.random.Generator, radius_m: float, name: str = "office") -> World:
    """An office floor: rooms off a main corridor, sometimes a side corridor (module
    docstring)."""
    width, height = float(rng.uniform(14.0, 20.0)), float(rng.uniform(10.0, 14.0))
    canvas = Canvas(width, height, solid=False, radius_m=radius_m)
    t = canvas.cells(float(rng.uniform(*WALL_THICKNESS_M))) * canvas.res
    c = float(rng.uniform(*CORRIDOR_WIDTH_M))
    y_lo = float(rng.uniform(0.4, 0.6)) * height - c / 2            # corridor floor (m)
    y_hi = y_lo + c
    for x0, y0, x1, y1 in ((0, 0, width, t), (0, height - t, width, height),
                           (0, 0, t, height), (width - t, 0, width, height),
                           (0, y_lo - t, width, y_lo), (0, y_hi, width, y_hi + t)):
        canvas.rect(x0, y0, x1, y1)
    strips = [(t, y_lo - t, True, [(t, width - t)]),           # (y0, y1, corridor above?, x spans)
              (y_hi + t, height - t, False, [(t, width - t)])]
    if rng.random() < 0.6:                                     # side corridor off the main one
        side = int(rng.integers(2))
        xv = float(rng.uniform(0.3, 0.7)) * width
        y0, y1, above, _ = strips[side]
        canvas.rect(xv - c / 2 - t, y0, xv - c / 2, y1)
        canvas.rect(xv + c / 2, y0, xv + c / 2 + t, y1)
        canvas.rect(xv - c / 2, y_lo - t if side == 0 else y_hi, xv + c / 2,
                    y_lo if side == 0 else y_hi + t, solid=False)   # the T-junction
        strips[side] = (y0, y1, above, [(t, xv - c / 2 - t), (xv + c / 2 + t, width - t)])
    doors: list[tuple[float, float, float, float]] = []        # door rectangles (m)
    for y0, y1, corridor_above, spans in strips:
        for span_index, (x_lo, x_hi) in enumerate(spans):
            rooms = _split(rng, x_lo, x_hi, (2.8, 4.5), t)
            for (_, b), (a_next, _) in pairwise(rooms):
                canvas.rect(b, y0, a_next, y1)                 # wall between two rooms
            for k, (a, b) in enumerate(rooms):
                # a door onto the side corridor faces away from the main one
                on_side = len(spans) == 2 and k == (len(rooms) - 1 if span_index == 0 else 0)
                inner = k > 0 and rng.random() < 0.2           # reached only via room k - 1
                if (inner or rng.random() < 0.25) and k > 0:   # door into room k - 1
                    w = _door_width(rng, canvas.res)
                    d = _door_along(rng, y0, y1, w)
                    doors.append((a - t, d, a, d + w))
                if inner:
                    continue
                w = _door_width(rng, canvas.res)
                if on_side and rng.random() < 0.5:
                    x_wall = b if span_index == 0 else a - t
                    d = _door_along(rng, y0, y1, w)
                    doors.append((x_wall, d, x_wall + t, d + w))
                else:
                    d = _door_along(rng, a, b, w)
                    doors.append((d, y1, d + w, y1 + t) if corridor_above
                                 else (d, y0 - t, d + w, y0))
    for x0, y0, x1, y1 in doors:
        canvas.rect(x0, y0, x1, y1, solid=False)
    _furnish(rng, canvas, strips, doors)
    return canvas.world(name, f"generated office {width:.1f} m x {height:.1f} m, corridor "
                              f"{c:.2f} m, walls {t:.2f} m, {len(doors)} doors")


def _furnish(rng: np.random.Generator, canvas: Canvas, strips, doors) -> None:
    """A few furniture blocks (0.5–1.6 m × 0.5–1.0 m) in the room strips, kept
    ``DOOR_KEEPOUT_M`` from every door and only where they leave the rooms passable."""
    keep = DOOR_KEEPOUT_M
    for _ in range(int(rng.integers(3, 8))):
        y0, y1, _, spans = strips[int(rng.integers(len(strips)))]
        x_lo, x_hi = spans[int(rng.integers(len(spans)))]
        w, h = float(rng.uniform(0.5, 1.6)), float(rng.uniform(0.5, 1.0))
        if rng.random() < 0.5:
            w, h = h, w
        if x_hi - x_lo < w or y1 - y0 < h:
            continue
        x, y = float(rng.uniform(x_lo, x_hi - w)), float(rng.uniform(y0, y1 - h))
        if any(x < dx1 + keep and x + w > dx0 - keep and y < dy1 + keep and y + h > dy0 - keep
               for dx0, dy0, dx1, dy1 in doors):
            continue
        canvas.try_add(partial(Canvas.rect, x0=x, y0=y, x1=x + w, y1=y + h))


# --------------------------------------------------------------------------- corridor

def _spanning_tree(rng: np.random.Generator, nx: int, ny: int) -> set[tuple]:
    """Edges ``((i, j), (i2, j2))`` of a random depth-first spanning tree of the
    ``nx`` × ``ny`` lattice (a recursive-backtracker maze: long runs, dead-end leaves)."""
    seen = {(int(rng.integers(nx)), int(rng.integers(ny)))}
    stack, edges = [next(iter(seen))], set()
    while stack:
        i, j = stack[-1]
        options = [(i + di, j + dj) for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1))
                   if 0 <= i + di < nx and 0 <= j + dj < ny and (i + di, j + dj) not in seen]
        if not options:
            stack.pop()
            continue
        nxt = options[int(rng.integers(len(options)))]
        edges.add(tuple(sorted(((i, j), nxt))))
        seen.add(nxt)
        stack.append(nxt)
    return edges


def corridor(rng: np.random.Generator, radius_m: float, name: str = "corridor") -> World:
    """A corridor network with side rooms (module docstring)."""
    nx, ny = int(rng.integers(4, 6)), int(rng.integers(3, 5))
    s = float(rng.uniform(4.4, 5.0))                           # lattice spacing (m)
    c = float(rng.uniform(*CORRIDOR_WIDTH_M))
    canvas = Canvas(nx * s, ny * s, solid=True, radius_m=radius_m)
    t = canvas.cells(float(rng.uniform(*WALL_THICKNESS_M))) * canvas.res
    edges = _spanning_tree(rng, nx, ny)
    lattice = [((i, j), (i + di, j + dj)) for i in range(nx) for j in range(ny)
               for di, dj in ((1, 0), (0, 1)) if i + di < nx and j + dj < ny]
    if rng.random() < 0.5:                                     # one loop
        missing = [e for e in lattice if e not in edges]
        edges.add(missing[int(rng.integers(len(missing)))])

    def centre(node):
        return (node[0] + 0.5) * s, (node[1] + 0.5) * s

    for a, b in sorted(edges):
        (xa, ya), (xb, yb) = centre(a), centre(b)
        canvas.rect(min(xa, xb) - c / 2, min(ya, yb) - c / 2, max(xa, xb) + c / 2,
                    max(ya, yb) + c / 2, solid=False)
    n_rooms = 0
    for i in range(nx - 1):
        for j in range(ny - 1):
            # the block between nodes (i, j) and (i + 1, j + 1): its sides that face a
            # corridor, as (edge, door rectangle maker)
            x0, y0 = centre((i, j))
            x1, y1 = centre((i + 1, j + 1))
            rx0, ry0, rx1, ry1 = x0 + c / 2 + t, y0 + c / 2 + t, x1 - c / 2 - t, y1 - c / 2 - t
            sides = [(((i, j), (i + 1, j)), "south"), (((i, j + 1), (i + 1, j + 1)), "north"),
                     (((i, j), (i, j + 1)), "west"), (((i + 1, j), (i + 1, j + 1)), "east")]
            open_sides = [side for edge, side in sides if edge in edges]
            fits = min(rx1 - rx0, ry1 - ry0) >= DOOR_WIDTH_M[1] + 2 * JAMB_M
            if not open_sides or rng.random() >= 0.45 or not fits:
                continue
            canvas.rect(rx0, ry0, rx1, ry1, solid=False)
            side = open_sides[int(rng.integers(len(open_sides)))]
            w = _door_width(rng, canvas.res)
            if side in ("south", "north"):
                d = _door_along(rng, rx0, rx1, w)
                yd = ry0 - t if side == "south" else ry1
                canvas.rect(d, yd, d + w, yd + t, solid=False)
            else:
                d = _door_along(rng, ry0, ry1, w)
                xd = rx0 - t if side == "west" else rx1
                canvas.rect(xd, d, xd + t, d + w, solid=False)
            n_rooms += 1
    return canvas.world(name, f"generated corridors on a {nx} x {ny} lattice of {s:.2f} m, "
                              f"width {c:.2f} m, walls {t:.2f} m, {n_rooms} side rooms")


# --------------------------------------------------------------------------- clutter

def _legs(canvas: Canvas, x: float, y: float, w: float, h: float, d: float) -> None:
    """Four legs of diameter ``d`` (m) at the corners of a ``w`` × ``h`` (m) frame."""
    for lx, ly in ((x, y), (x + w, y), (x, y + h), (x + w, y + h)):
        canvas.disc(lx, ly, d)


def clutter(rng: np.random.Generator, radius_m: float, name: str = "clutter") -> World:
    """A walled hall full of posts, chairs, tables and boxes (module docstring)."""
    width, height = float(rng.uniform(10.0, 14.0)), float(rng.uniform(8.0, 11.0))
    canvas = Canvas(width, height, solid=False, radius_m=radius_m)
    t = canvas.cells(float(rng.uniform(*WALL_THICKNESS_M))) * canvas.res
    for x0, y0, x1, y1 in ((0, 0, width, t), (0, height - t, width, height),
                           (0, 0, t, height), (width - t, 0, width, height)):
        canvas.rect(x0, y0, x1, y1)
    n_items = round(width * height * float(rng.uniform(0.6, 1.0)))   # tries, 0.6–1 per m²
    placed = 0
    for _ in range(n_items):
        kind = int(rng.choice(4, p=[0.4, 0.25, 0.15, 0.2]))
        d = float(rng.uniform(*LEG_DIAMETER_M))
        if kind == 0:                                          # post
            w = h = 0.0
        elif kind == 1:                                        # chair
            w = h = float(rng.uniform(0.4, 0.5))
        elif kind == 2:                                        # table
            w, h = float(rng.uniform(0.8, 1.6)), float(rng.uniform(0.6, 0.9))
        else:                                                  # box
            w, h = float(rng.uniform(0.3, 0.8)), float(rng.uniform(0.3, 0.8))
        x = float(rng.uniform(t + 0.3, width - t - 0.3 - w))
        y = float(rng.uniform(t + 0.3, height - t - 0.3 - h))
        draw = (partial(Canvas.disc, x=x, y=y, diameter_m=d) if kind == 0
                else partial(_legs, x=x, y=y, w=w, h=h, d=d) if kind in (1, 2)
                else partial(Canvas.rect, x0=x, y0=y, x1=x + w, y1=y + h))
        placed += canvas.try_add(draw)
    return canvas.world(name, f"generated clutter hall {width:.1f} m x {height:.1f} m, "
                              f"{placed} obstacles")


GENERATORS: dict[str, Callable[..., World]] = {"office": office, "corridor": corridor,
                                               "clutter": clutter}


def generate_world(family: str, rng: np.random.Generator, *, radius_m: float,
                   name: str | None = None) -> World:
    """Draw one world of ``family`` (one of ``FAMILIES``).

    Parameters
    ----------
    family : str
    rng : numpy.random.Generator
        The only source of randomness: the same state gives the same grid.
    radius_m : float
        Vehicle radius (m): obstacles added after the walls keep gaps of at least
        2·(radius_m + ``CLEARANCE_MARGIN_M``).
    name : str, optional
        The world's name (default: the family).

    Raises
    ------
    ValueError
        An unknown family (the message lists the accepted ones).
    """
    if family not in GENERATORS:
        raise ValueError(f"unknown world family {family!r} (accepted: {', '.join(FAMILIES)})")
    return GENERATORS[family](rng, radius_m, name or family)
