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
  feature left. The cells whose distance changed are returned, so the layer built on the
  field redoes only those.

The fields serve the route of ``vfh-star-global`` (``planning.route_incremental``), whose
cost needs distances only up to the vehicle radius plus the soft margin (about 12 cells
of 0.075 m): the whole-grid transforms each replan made are gone.
"""

from __future__ import annotations

import numpy as np

from sonarnav.jit import kernel

FAR = 1 << 30                 # beyond reach: no feature within reach cells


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
def build_field(status, bits: int, want: int, reach: int, out) -> None:
    """The whole field into ``out`` (int32 ``[iy, ix]``): module docstring, ``build``."""
    h, w = status.shape
    cap = reach + 1
    column = np.empty((h, w), dtype=np.int32)
    for ix in range(w):
        last = -cap
        for iy in range(h):
            if (status[iy, ix] & bits) == want:
                last = iy
            column[iy, ix] = min(iy - last, cap)
        last = h - 1 + cap
        for iy in range(h - 1, -1, -1):
            if (status[iy, ix] & bits) == want:
                last = iy
            column[iy, ix] = min(column[iy, ix], last - iy, cap)
    limit = reach * reach
    for iy in range(h):
        for ix in range(w):
            best = FAR
            v = column[iy, ix]
            if v <= reach:
                best = v * v
            for dx in range(1, reach + 1):
                if dx * dx >= best:
                    break
                if ix - dx >= 0:
                    v = column[iy, ix - dx]
                    if v <= reach and v * v + dx * dx < best:
                        best = v * v + dx * dx
                if ix + dx < w:
                    v = column[iy, ix + dx]
                    if v <= reach and v * v + dx * dx < best:
                        best = v * v + dx * dx
            out[iy, ix] = best if best <= limit else FAR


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

    def apply(self, status: np.ndarray, cells: np.ndarray, before: np.ndarray,
              mark: np.ndarray, stamp: int, changed: np.ndarray, n_changed: int) -> int:
        """Update after ``cells`` flipped from ``before`` to their bits in ``status``;
        appends the cells whose distance changed to ``changed`` (``apply_flips``)."""
        return apply_flips(self.field, status, self.bits, self.want, self.offsets, cells,
                           before, self._queued, self._again, mark, stamp, changed,
                           n_changed)

    def distance_m(self, resolution: float) -> np.ndarray:
        """The field in metres: √(cells²) × ``resolution``, inf where ``FAR`` (the form of
        ``distance_transform_edt(…) * resolution`` where that is within reach)."""
        out = np.sqrt(self.field.astype(float)) * resolution
        out[self.field == FAR] = np.inf
        return out
