"""Compiled kernels of the truth world (``sonarnav.jit``): the least distance from a point
to the solid squares near it, walked through the surface's ``Buckets``."""

from __future__ import annotations

import math

from sonarnav.jit import kernel


@kernel
def bucket_range(lo: float, hi: float, origin: float, size: float, n: int) -> tuple[int, int]:
    """The buckets ``first … last`` (inclusive, clipped to 0 … n − 1) along one axis that
    hold every point with a coordinate in ``[lo, hi]`` (m); ``first > last`` if none."""
    first = math.floor((lo - origin) / size)
    last = math.floor((hi - origin) / size)
    return max(first, 0), min(last, n - 1)


@kernel
def nearest_square_distance(x: float, y: float, reach: float, half: float, x0: float,
                            y0: float, size: float, nx: int, ny: int, start, xs,
                            ys) -> float:
    """Least distance (m) from ``(x, y)`` to the closed squares of half side ``half`` (m)
    centred on the bucketed points (``Buckets``) that lie within the box ``x ± reach``,
    ``y ± reach`` (m), and possibly a few more; ``math.inf`` if there are none.

    The same arithmetic, square by square, as ``World.clearance``'s reference: the
    per-axis gaps ``max(|x − cx| − half, 0)``, their squared sum, then one square root.
    """
    bx0, bx1 = bucket_range(x - reach, x + reach, x0, size, nx)
    by0, by1 = bucket_range(y - reach, y + reach, y0, size, ny)
    best = math.inf
    for by in range(by0, by1 + 1):
        for bx in range(bx0, bx1 + 1):
            b = by * nx + bx
            for i in range(start[b], start[b + 1]):
                dx = abs(x - xs[i]) - half
                dy = abs(y - ys[i]) - half
                if dx < 0.0:
                    dx = 0.0
                if dy < 0.0:
                    dy = 0.0
                d2 = dx * dx + dy * dy
                if d2 < best:
                    best = d2
    return math.sqrt(best)


@kernel
def point_clearance(x: float, y: float, grid, occupied, near_x, near_y, half: float,
                    buckets, start, xs, ys) -> float:
    """``World.clearance`` of one point (m), whole: 0 outside the map and in occupied cells,
    else ``nearest_square_distance`` within the reach ``|p − q| + half·√2 + slack``, ``q``
    the nearest solid point of the cell's centre.

    ``grid`` = (x_min, x_max, y_min, y_max, resolution, width, height, slack) and
    ``buckets`` = (x0, y0, size, nx, ny), float64 arrays.
    """
    x_min, x_max, y_min, y_max, res = grid[0], grid[1], grid[2], grid[3], grid[4]
    if not (x_min <= x < x_max and y_min <= y < y_max):
        return 0.0
    ix = min(int((x - x_min) / res), int(grid[5]) - 1)
    iy = min(int((y - y_min) / res), int(grid[6]) - 1)
    if occupied[iy, ix]:
        return 0.0
    reach = math.hypot(x - near_x[iy, ix], y - near_y[iy, ix]) + half * math.sqrt(2.0) + grid[7]
    return nearest_square_distance(x, y, reach, half, buckets[0], buckets[1], buckets[2],
                                   int(buckets[3]), int(buckets[4]), start, xs, ys)
