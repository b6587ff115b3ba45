"""What changed on a certainty grid since a layer last looked: the cells whose status
flipped.

A layer that keeps state derived from the map (the route of ``vfh-star-global``: its
distance fields, cost map and search) needs, between two looks, the cells whose
*status* changed, not their counts. The status of a cell is two bits:

* ``OCCUPIED``: ``counts >= threshold`` (``CertaintyGrid.occupied``);
* ``UNDECLARED``: no beam has declared it free yet — never covered, or echoed and not yet
  de-voted below ``max(initial, 1)`` (``CertaintyGrid.undeclared_window``).

``MapTracker`` keeps the status of every cell as last seen. ``sync`` reads only the
change-tracking tiles the grid's kernels stamped since (``mapping.kernels.stamp_tiles``),
compares their cells with the kept status, and returns the cells that flipped, with
their status before; a few microseconds per tile, nothing for the rest of the grid.
"""

from __future__ import annotations

import numpy as np

from sonarnav.jit import kernel
from sonarnav.mapping.kernels import TILE_SHIFT

OCCUPIED = 1
UNDECLARED = 2


def status_array(grid) -> np.ndarray:
    """The status bits (uint8 ``[iy, ix]``, module docstring) of every cell of ``grid``."""
    occupied = grid.counts >= grid.config.threshold
    undeclared = ~grid.explored | (grid.echoed & (grid.counts >= max(grid.config.initial, 1)))
    return (occupied * np.uint8(OCCUPIED) | undeclared * np.uint8(UNDECLARED)).astype(np.uint8)


@kernel
def diff_tiles(counts, explored, echoed, status, stamps, since: int, threshold: int,
               declared_below: int, cells, before) -> int:
    """Compare the cells of every tile stamped after ``since`` with ``status`` (uint8
    ``[iy, ix]``, updated in place): the flat index of each cell whose status flipped goes
    to ``cells`` and its old status to ``before`` (both as long as the grid); returns how
    many flipped. ``declared_below`` is ``max(initial, 1)``."""
    h, w = counts.shape
    n = 0
    for ty in range(stamps.shape[0]):
        for tx in range(stamps.shape[1]):
            if stamps[ty, tx] <= since:
                continue
            y0, x0 = ty << TILE_SHIFT, tx << TILE_SHIFT
            for iy in range(y0, min(y0 + (1 << TILE_SHIFT), h)):
                for ix in range(x0, min(x0 + (1 << TILE_SHIFT), w)):
                    c = counts[iy, ix]
                    now = 0
                    if c >= threshold:
                        now |= OCCUPIED
                    if not explored[iy, ix] or (echoed[iy, ix] and c >= declared_below):
                        now |= UNDECLARED
                    old = status[iy, ix]
                    if now != old:
                        status[iy, ix] = now
                        cells[n] = iy * w + ix
                        before[n] = old
                        n += 1
    return n


class MapTracker:
    """The status of every cell of one grid as last seen, and the cells that flipped
    since (module docstring).

    ``follows(grid)`` says whether ``grid`` is the grid last seen or a later state of it
    (the same ``lineage``, e.g. a copy taken later in the same flight); ``sync(grid)``
    then returns ``(cells, before)``: flat indices ``iy * width + ix`` of the cells whose
    status flipped, and their old status bits (views into buffers that the next ``sync``
    overwrites). ``status`` is the status after the sync.
    """

    def __init__(self, grid) -> None:
        self.lineage = grid.lineage
        self.shape = grid.counts.shape
        self.status = status_array(grid)
        self.seen = grid.update_count
        self._cells = np.empty(self.status.size, dtype=np.int32)
        self._before = np.empty(self.status.size, dtype=np.uint8)

    def follows(self, grid) -> bool:
        """True if ``grid`` is the grid last seen, or a later state of it."""
        return (grid.lineage == self.lineage and grid.counts.shape == self.shape
                and grid.update_count >= self.seen)

    def sync(self, grid) -> tuple[np.ndarray, np.ndarray]:
        """The cells of ``grid`` whose status flipped since the last look, and their old
        status (class docstring); ``grid`` must be followed (``follows``)."""
        cfg = grid.config
        n = diff_tiles(grid.counts, grid.explored, grid.echoed, self.status, grid.tile_stamps,
                       self.seen, cfg.threshold, max(cfg.initial, 1), self._cells,
                       self._before)
        self.seen = grid.update_count
        return self._cells[:n], self._before[:n]
