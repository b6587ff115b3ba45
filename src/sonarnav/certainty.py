"""The certainty grid of chapter 3: voting and de-voting on a Cartesian grid.

Every cell holds an integer certainty ``c`` in ``[0, c_max]`` (default 20); a cell is
occupied when ``c >= threshold`` (10). All cells start at ``initial`` (9), just below the
threshold, so unexplored space is "probably free, quick to confirm" (§3.2).
"""

from __future__ import annotations

import numpy as np

from sonarnav.config import GridConfig
from sonarnav.geometry import GridGeometry


class CertaintyGrid:
    """Certainty counts ``counts[iy, ix]`` (int16) over a ``GridGeometry``.

    Parameters
    ----------
    geometry : GridGeometry
        Placement and cell size of the grid (``config.cell_m`` is not consulted here).
    config : GridConfig
        Vote increments, clamp, threshold and initial value.
    """

    def __init__(self, geometry: GridGeometry, config: GridConfig | None = None) -> None:
        self.geometry = geometry
        self.config = config or GridConfig()
        self.counts = np.full(geometry.shape, self.config.initial, dtype=np.int16)

    @property
    def threshold(self) -> int:
        """Votes at which a cell counts as occupied."""
        return self.config.threshold

    @property
    def occupied(self) -> np.ndarray:
        """Boolean array ``[iy, ix]``: cells at or above the occupancy threshold."""
        return self.counts >= self.config.threshold

    def window(self, x: float, y: float, size: int) -> np.ndarray:
        """Active window: the ``size × size`` counts centred on the cell containing (x, y).

        ``window[j, i]`` follows the grid convention (row 0 at the bottom); the vehicle's
        cell is ``window[size // 2, size // 2]``. Cells beyond the grid read 0 (free):
        the grid is laid out larger than the world, whose bounds the sonars see.
        """
        if size < 1 or size % 2 == 0:
            raise ValueError(f"active window size must be a positive odd number of cells, "
                             f"got {size!r}")
        ix, iy = self.geometry.world_to_cell(x, y)
        half = size // 2
        out = np.zeros((size, size), dtype=self.counts.dtype)
        h, w = self.geometry.shape
        y0, y1 = iy - half, iy + half + 1
        x0, x1 = ix - half, ix + half + 1
        sy0, sy1 = max(y0, 0), min(y1, h)
        sx0, sx1 = max(x0, 0), min(x1, w)
        if sy0 < sy1 and sx0 < sx1:
            out[sy0 - y0:sy1 - y0, sx0 - x0:sx1 - x0] = self.counts[sy0:sy1, sx0:sx1]
        return out
