"""The free-space layer over the vehicle's own certainty grid: which cells a disc of the
vehicle's radius may occupy, kept up to date cell by cell.

One layer, built once per map and planner, that the global layers share: the route of
``vfh-star-global`` (``planning.route_incremental``) takes its cost from it, and the
sampling planners (``planning.sampling``) their state validity.

* **status** (``mapping.tracking``): per cell, occupied (count >= threshold) and
  undeclared (no beam has declared it free), with the cells that flipped since the
  last ``sync``;
* **clearance**: two truncated distance fields (``mapping.distance``) — to the nearest
  occupied cell, exact up to ``occupied_reach`` cells, and to the nearest undeclared
  cell that is not occupied, exact up to ``unknown_reach`` cells;
* **blocked**: a cell whose centre lies within a blocking radius ``block_m`` (m) of an
  occupied cell's centre — ``sqrt(d²)·resolution <= block_m``, the arithmetic of
  ``route_kernels.cell_cost`` (an infinite route cost there), so the route and every
  validity check agree cell for cell. ``block_m`` must not exceed the occupied reach.
"""

from __future__ import annotations

import numpy as np

from sonarnav.mapping.distance import FAR, TruncatedDistance, append_unmarked
from sonarnav.mapping.tracking import OCCUPIED, UNDECLARED, MapTracker


class FreeSpace:
    """Status, clearance and blocked cells of one grid (module docstring).

    ``follows(grid)``: ``grid`` is the grid this layer was built from, or a later state
    of it; ``sync(grid, mark, stamp, changed, n)`` then brings the layer up to date and
    appends the cells whose status or clearance changed to ``changed`` (each once, by
    ``mark == stamp``), returning the new length and the number of status flips.
    """

    def __init__(self, grid, occupied_reach: int, unknown_reach: int) -> None:
        g = grid.geometry
        self.resolution = g.resolution
        self.shape = g.shape
        self.occupied_reach = occupied_reach
        self.tracker = MapTracker(grid)
        self.status = self.tracker.status.reshape(-1)
        self.occupied = TruncatedDistance(self.tracker.status, OCCUPIED, OCCUPIED,
                                          occupied_reach)
        self.unknown = TruncatedDistance(self.tracker.status, OCCUPIED | UNDECLARED,
                                         UNDECLARED, unknown_reach)

    def follows(self, grid) -> bool:
        """True if ``grid`` is the grid of this layer, or a later state of it."""
        return self.tracker.follows(grid) and grid.geometry.resolution == self.resolution

    def sync(self, grid, mark: np.ndarray, stamp: int, changed: np.ndarray,
             n: int) -> tuple[int, int]:
        """Take in what changed in ``grid`` since the last sync (class docstring)."""
        cells, before = self.tracker.sync(grid)
        status = self.tracker.status
        n = self.occupied.apply(status, cells, before, mark, stamp, changed, n)
        n = self.unknown.apply(status, cells, before, mark, stamp, changed, n)
        return append_unmarked(cells, mark, stamp, changed, n), len(cells)

    @property
    def occupied_d2(self) -> np.ndarray:
        """Squared distance (cells², flat) to the nearest occupied cell; ``FAR`` beyond
        the reach."""
        return self.occupied.field.reshape(-1)

    @property
    def unknown_d2(self) -> np.ndarray:
        """Squared distance (cells², flat) to the nearest undeclared cell that is not
        occupied; ``FAR`` beyond the reach."""
        return self.unknown.field.reshape(-1)

    def blocked(self, block_m: float) -> np.ndarray:
        """Boolean ``[iy, ix]``: the cells within ``block_m`` (m) of an occupied cell
        (module docstring)."""
        if block_m > self.occupied_reach * self.resolution:
            raise ValueError(f"blocking radius {block_m} m exceeds the field's reach "
                             f"({self.occupied_reach} cells of {self.resolution} m)")
        d2 = self.occupied.field
        return (d2 != FAR) & (np.sqrt(d2) * self.resolution <= block_m)

    def undeclared(self) -> np.ndarray:
        """Boolean ``[iy, ix]``: the cells no beam has declared free (occupied ones
        included)."""
        return (self.tracker.status & UNDECLARED) != 0
