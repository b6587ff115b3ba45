"""Truncated distance fields on a grid, kept up to date cell by cell.

``TruncatedDistance`` holds, for every cell, the squared distance (in cells², an exact
integer) from its centre to the nearest centre of a *feature* cell, exact up to
``reach²`` and ``FAR`` beyond: what ``scipy.ndimage.distance_transform_edt`` gives for
every cell nearer than ``reach`` cells to a feature (its distance is the square root of
the same integer), computed only where it matters. The features are the cells whose
status bits (``mapping.tracking``) masked by ``bits`` equal ``want``: the occupied cells,
or the undeclared cells that are not occupied.

* ``build``: the whole field, exact, in two passes — the distance to the nearest feature
  along each column, then per cell the least ``dy² + dx²`` over the columns within
  ``reach`` (the nearest feature within ``reach`` lies in one of them);
* ``apply``: after cells flipped status, a feature that appeared lowers the cells within
  ``reach`` of it (a brushfire of one disc); one that went lets the cells whose distance
  it gave search again, ring by ring outwards in order of distance, for the nearest
  feature left. Many flips in few places (a sonar sweep declaring a fan of cells free)
  are cheaper the other way: the windows round them (the tiles of ``TILE`` cells that
  hold a flip, grown by the tiles within reach) are recomputed as ``build`` does.
  Either way the cells whose distance changed are returned, so the layer built on the
  field redoes only those.

The fields serve the route of ``vfh-star-global`` (``planning.route_incremental``), whose
cost needs distances only up to the vehicle radius plus the soft margin (about 12 cells
of 0.075 m): the whole-grid transforms each replan made are gone.
"""

from __future__ import annotations

import numpy as np

from sonarnav.jit import kernel
from sonarnav.mapping.kernels import TILE_SHIFT

FAR = 1 << 30                 # beyond reach: no feature within reach cells
TILE = 1 << TILE_SHIFT        # cells a side of the windows ``apply`` recomputes
WINDOW_CELL_COST = 1          # work of one window cell recomputed, in offsets of a flip (measured)


def disc_offsets(reach: int) -> np.ndarray:
    """The offsets ``(dx, dy, dx² + dy²)`` (int32, shape (n, 3)) of every cell within
    ``reach`` cells of the origin, nearest first (ties in row-major order)."""
    d = np.arange(-reach, reach + 1)
    dy, dx = np.meshgrid(d, d, indexing="ij")
    d2 = dx * dx + dy * dy
    keep = d2 <= reach * reach
    table = np.column_stack([dx[keep], dy[keep], d2[keep]]).astype(np.int32)
    return table[np.argsort(table[:, 2], kind="stable")]


@kernel
def append_unmarked(cells, mark, stamp: int, changed, n_changed: int) -> int:
    """Append each of ``cells`` not yet marked ``stamp`` to ``changed`` (and mark it)."""
    for k in range(cells.shape[0]):
        i = cells[k]
        if mark[i] != stamp:
            mark[i] = stamp
            changed[n_changed] = i
            n_changed += 1
    return n_changed


@kernel
def window_field(status, bits: int, want: int, reach: int, x0: int, y0: int, x1: int,
                 y1: int, field, mark, stamp: int, changed, n_changed: int) -> int:
    """The field of the cells ``[y0, y1) × [x0, x1)`` recomputed from ``status`` alone,
    exact (module docstring, ``build``): per column the distance to the nearest feature
    within ``reach`` rows (from the rows ``reach`` beyond the window), then per cell the
    least ``dy² + dx²`` over the columns within ``reach``. Every cell whose value changes
    is written to ``field`` and appended to ``changed`` as in ``apply_flips``; returns the
    new length of ``changed``."""
    h, w = status.shape
    cap = reach + 1
    cx0, cx1 = max(x0 - reach, 0), min(x1 + reach, w)
    ry0, ry1 = max(y0 - reach, 0), min(y1 + reach, h)
    column = np.empty((y1 - y0, cx1 - cx0), dtype=np.int32)
    for ix in range(cx0, cx1):
        last = ry0 - cap
        for iy in range(ry0, y1):
            if (status[iy, ix] & bits) == want:
                last = iy
            if iy >= y0:
                column[iy - y0, ix - cx0] = min(iy - last, cap)
        last = ry1 - 1 + cap
        for iy in range(ry1 - 1, y0 - 1, -1):
            if (status[iy, ix] & bits) == want:
                last = iy
            if iy < y1:
                column[iy - y0, ix - cx0] = min(column[iy - y0, ix - cx0], last - iy, cap)
    limit = reach * reach
    left = np.empty(cx1 - cx0, dtype=np.int64)     # the nearest column with a feature
    right = np.empty(cx1 - cx0, dtype=np.int64)    # within reach, on either side
    for iy in range(y0, y1):
        row = column[iy - y0]
        near = -cap - reach
        for k in range(cx1 - cx0):
            if row[k] <= reach:
                near = k
            left[k] = near
        near = cx1 - cx0 + cap + reach
        for k in range(cx1 - cx0 - 1, -1, -1):
            if row[k] <= reach:
                near = k
            right[k] = near
        for ix in range(x0, x1):
            best = FAR
            v = row[ix - cx0]
            if v <= reach:
                best = v * v
            first = min(ix - cx0 - left[ix - cx0], right[ix - cx0] - (ix - cx0))
            for dx in range(max(first, 1), reach + 1):
                if dx * dx >= best:
                    break
                if ix - dx >= cx0:
                    v = row[ix - dx - cx0]
                    if v <= reach and v * v + dx * dx < best:
                        best = v * v + dx * dx
                if ix + dx < cx1:
                    v = row[ix + dx - cx0]
                    if v <= reach and v * v + dx * dx < best:
                        best = v * v + dx * dx
            value = best if best <= limit else FAR
            if field[iy, ix] != value:
                field[iy, ix] = value
                i = iy * w + ix
                if mark[i] != stamp:
                    mark[i] = stamp
                    changed[n_changed] = i
                    n_changed += 1
    return n_changed


def build_field(status: np.ndarray, bits: int, want: int, reach: int,
                out: np.ndarray) -> None:
    """The whole field into ``out`` (int32 ``[iy, ix]``): module docstring, ``build``."""
    h, w = status.shape
    out.fill(-1)
    window_field(status, bits, want, reach, 0, 0, w, h, out, np.zeros(h * w, np.int32), 1,
                 np.empty(h * w, np.int32), 0)


@kernel
def _nearest(status, bits: int, want: int, offsets, ix: int, iy: int) -> int:
    """The squared distance from cell ``(ix, iy)`` to the nearest feature within the
    offsets' reach (``FAR`` if none), searching the offsets nearest first."""
    h, w = status.shape
    for k in range(offsets.shape[0]):
        jx, jy = ix + offsets[k, 0], iy + offsets[k, 1]
        if 0 <= jx < w and 0 <= jy < h and (status[jy, jx] & bits) == want:
            return offsets[k, 2]
    return FAR


@kernel
def apply_flips(field, status, bits: int, want: int, offsets, cells, before, queued,
                again, mark, stamp: int, changed, n_changed: int) -> int:
    """Bring ``field`` up to date after the cells ``cells`` (flat indices) flipped from the
    status bits ``before`` to those now in ``status``: module docstring, ``apply``.

    ``queued`` (int32, flat, all below ``stamp`` on entry) and ``again`` (int32, as long as
    the grid) are scratch. Every cell whose value changed is appended to ``changed`` from
    ``n_changed`` on, unless ``mark`` (int32, flat) already holds ``stamp`` for it (a cell
    goes in once per stamp); returns the new length of ``changed``.
    """
    h, w = status.shape
    flat = field.reshape(-1)
    state = status.reshape(-1)
    n_again = 0
    for k in range(cells.shape[0]):          # features gone: who took its distance from them
        c = cells[k]
        if (before[k] & bits) != want or (state[c] & bits) == want:
            continue
        fy, fx = c // w, c % w
        for j in range(offsets.shape[0]):
            jx, jy = fx + offsets[j, 0], fy + offsets[j, 1]
            if 0 <= jx < w and 0 <= jy < h:
                i = jy * w + jx
                if flat[i] == offsets[j, 2] and queued[i] != stamp:
                    queued[i] = stamp
                    again[n_again] = i
                    n_again += 1
    for k in range(cells.shape[0]):          # features new: a brushfire of one disc
        c = cells[k]
        if (before[k] & bits) == want or (state[c] & bits) != want:
            continue
        fy, fx = c // w, c % w
        for j in range(offsets.shape[0]):
            jx, jy = fx + offsets[j, 0], fy + offsets[j, 1]
            if 0 <= jx < w and 0 <= jy < h:
                i = jy * w + jx
                if offsets[j, 2] < flat[i]:
                    flat[i] = offsets[j, 2]
                    if mark[i] != stamp:
                        mark[i] = stamp
                        changed[n_changed] = i
                        n_changed += 1
    for k in range(n_again):                 # search again, nearest first
        i = again[k]
        value = _nearest(status, bits, want, offsets, i % w, i // w)
        if value != flat[i]:
            flat[i] = value
            if mark[i] != stamp:
                mark[i] = stamp
                changed[n_changed] = i
                n_changed += 1
    return n_changed


@kernel
def window_rects(cells, w: int, h: int, grow: int, out):
    """Rectangles ``(x0, y0, x1, y1)`` (cells, end exclusive, disjoint; a view of ``out``)
    covering every cell within ``grow`` tiles of ``TILE`` cells of one of ``cells``
    (flat): the tiles holding them, grown by a square of ``grow`` tiles, as runs along
    each row of tiles, a run merged with the one above when they span the same columns."""
    rows, cols = (h + TILE - 1) // TILE, (w + TILE - 1) // TILE
    tiles = np.zeros((rows, cols), dtype=np.bool_)
    for c in cells:
        ty, tx = c // w // TILE, c % w // TILE
        for y in range(max(ty - grow, 0), min(ty + grow + 1, rows)):
            for x in range(max(tx - grow, 0), min(tx + grow + 1, cols)):
                tiles[y, x] = True
    n = 0
    above_end = np.full(cols, -1, dtype=np.int64)     # the end of the run that began at a
    above_rect = np.full(cols, -1, dtype=np.int64)    # column in the row above, its rectangle
    for ty in range(rows):
        here_end = np.full(cols, -1, dtype=np.int64)
        here_rect = np.full(cols, -1, dtype=np.int64)
        tx = 0
        while tx < cols:
            if not tiles[ty, tx]:
                tx += 1
                continue
            end = tx
            while end < cols and tiles[ty, end]:
                end += 1
            x0, x1 = tx * TILE, min(end * TILE, w)
            y1 = min((ty + 1) * TILE, h)
            r = above_rect[tx]
            if r >= 0 and above_end[tx] == end:          # the same columns as above
                out[r, 3] = y1
            else:
                r = n
                out[n, 0], out[n, 1], out[n, 2], out[n, 3] = x0, ty * TILE, x1, y1
                n += 1
            here_end[tx], here_rect[tx] = end, r
            tx = end
        above_end, above_rect = here_end, here_rect
    return out[:n]


@kernel
def apply_windows(status, bits: int, want: int, reach: int, rects, field, mark, stamp: int,
                  changed, n_changed: int) -> int:
    """``window_field`` over each rectangle ``(x0, y0, x1, y1)`` of ``rects``."""
    for k in range(rects.shape[0]):
        n_changed = window_field(status, bits, want, reach, rects[k, 0], rects[k, 1],
                                 rects[k, 2], rects[k, 3], field, mark, stamp, changed,
                                 n_changed)
    return n_changed


class TruncatedDistance:
    """The squared distance (cells²) from every cell to the nearest feature, exact up to
    ``reach²`` and ``FAR`` beyond (module docstring). ``field`` is int32 ``[iy, ix]``;
    features are the cells whose ``status & bits == want``."""

    def __init__(self, status: np.ndarray, bits: int, want: int, reach: int) -> None:
        self.bits, self.want, self.reach = bits, want, reach
        self.offsets = disc_offsets(reach)
        self.field = np.empty(status.shape, dtype=np.int32)
        build_field(status, bits, want, reach, self.field)
        self._queued = np.zeros(status.size, dtype=np.int32)
        self._again = np.empty(status.size, dtype=np.int32)
        tiles = -(-status.shape[0] // TILE) * -(-status.shape[1] // TILE)
        self._rects = np.empty((tiles, 4), dtype=np.int64)

    def apply(self, status: np.ndarray, cells: np.ndarray, before: np.ndarray,
              mark: np.ndarray, stamp: int, changed: np.ndarray, n_changed: int,
              *, method: str = "auto") -> int:
        """Update after ``cells`` flipped from ``before`` to their bits in ``status``;
        appends the cells whose distance changed to ``changed``.

        Cell by cell (``apply_flips``, ``method="flips"``) or, for many flips in few
        places, by recomputing the windows round them (``window_field`` over the tiles of
        ``TILE`` cells holding a flip and their neighbours within reach,
        ``method="windows"``); ``"auto"`` takes whichever the work model
        (``WINDOW_CELL_COST``) says is less work. Both give the same field and report."""
        flat = status.reshape(-1)
        moved = ((before & self.bits) == self.want) != ((flat[cells] & self.bits) == self.want)
        cells, before = cells[moved], before[moved]
        if not len(cells):
            return n_changed
        h, w = status.shape
        windows = window_rects(cells, w, h, -(-self.reach // TILE), self._rects)
        if method == "auto":
            area = int(((windows[:, 2] - windows[:, 0]) * (windows[:, 3] - windows[:, 1])).sum())
            method = ("windows" if WINDOW_CELL_COST * area < len(cells) * len(self.offsets)
                      else "flips")
        if method == "flips":
            return apply_flips(self.field, status, self.bits, self.want, self.offsets, cells,
                               before, self._queued, self._again, mark, stamp, changed,
                               n_changed)
        return apply_windows(status, self.bits, self.want, self.reach, windows, self.field,
                             mark, stamp, changed, n_changed)

    def distance_m(self, resolution: float) -> np.ndarray:
        """The field in metres: √(cells²) × ``resolution``, inf where ``FAR`` (the form of
        ``distance_transform_edt(…) * resolution`` where that is within reach)."""
        out = np.sqrt(self.field.astype(float)) * resolution
        out[self.field == FAR] = np.inf
        return out
