"""The active window of the certainty grid at and beyond the grid's edges, against a
cell-by-cell reference (mutants of ``CertaintyGrid._window_of`` survived the suite)."""

import numpy as np
import pytest

from sonarnav.geometry import GridGeometry
from sonarnav.mapping.certainty import CertaintyGrid


def reference_window(array, ix, iy, size, outside):
    half = size // 2
    out = np.full((size, size), outside, dtype=array.dtype)
    h, w = array.shape
    for j in range(size):
        for i in range(size):
            y, x = iy - half + j, ix - half + i
            if 0 <= y < h and 0 <= x < w:
                out[j, i] = array[y, x]
    return out


@pytest.mark.parametrize(("ix", "iy"), [(0, 0), (9, 9), (0, 9), (4, 5), (1, 8), (-2, 3),
                                        (12, 4)])
@pytest.mark.parametrize("size", [1, 3, 5])
def test_window_matches_the_cell_by_cell_reference(ix, iy, size):
    # a 10 × 10 grid of 1 m cells whose counts are all different; the window is centred
    # on the cell containing the point, cells beyond the grid read 0 (free)
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 10, 10))
    grid.counts[:] = np.arange(1, 101, dtype=np.int16).reshape(10, 10)
    x, y = ix + 0.5, iy + 0.5
    got = grid.window(x, y, size)
    assert got.dtype == grid.counts.dtype
    np.testing.assert_array_equal(got, reference_window(grid.counts, ix, iy, size, 0))
    if hasattr(grid, "explored_window"):         # beyond the grid: explored (and free)
        grid.explored[:] = np.arange(100).reshape(10, 10) % 3 == 0
        np.testing.assert_array_equal(grid.explored_window(x, y, size),
                                      reference_window(grid.explored, ix, iy, size, True))


def test_window_size_must_be_a_positive_odd_number():
    grid = CertaintyGrid(GridGeometry(0.0, 0.0, 1.0, 10, 10))
    for size in (0, 2, -1):
        with pytest.raises(ValueError, match="positive odd number of cells"):
            grid.window(5.0, 5.0, size)
