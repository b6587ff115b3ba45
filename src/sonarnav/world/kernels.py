"""Compiled kernels of the truth world (``sonarnav.jit``): the least distance from a point
to the solid squares near it, walked through the surface's ``Buckets``."""

from __future__ import annotations

import math

import numpy as np

from sonarnav import detmath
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
def point_clearance(x: float, y: float, cap: float, grid, occupied, half: float, buckets,
                    bound, start, xs, ys) -> float:
    """``min(World.clearance, cap)`` of one point (m): 0 outside the map and in occupied
    cells, else ``nearest_square_distance`` within the reach ``bound + half·√2`` of the
    point's bucket (``Buckets.bound`` caps the distance to the nearest square's centre,
    and the nearest square's centre lies within half·√2 of the nearest square).

    With a finite ``cap`` (m) only the squares within ``cap + half·√2`` are searched, and
    none where the buckets show that every square is farther than ``cap``: exact below
    the cap, ``cap`` above it; ``math.inf`` gives the exact clearance.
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
    size, nx, ny = buckets[2], int(buckets[3]), int(buckets[4])
    bx = min(max(math.floor((x - buckets[0]) / size), 0), nx - 1)
    by = min(max(math.floor((y - buckets[1]) / size), 0), ny - 1)
    diag = half * math.sqrt(2.0)
    # bound = (D + √2)·size, so every square centre is at least (D − √2)·size away
    if bound[by, bx] - 2.0 * math.sqrt(2.0) * size - diag >= cap:
        return cap
    reach = min(bound[by, bx], cap) + diag + grid[7]
    return min(nearest_square_distance(x, y, reach, half, buckets[0], buckets[1], size, nx,
                                       ny, start, xs, ys), cap)


@kernel
def many_clearance(px, py, cap: float, grid, occupied, half: float, buckets, bound, start,
                   xs, ys):
    """``point_clearance`` of every point of the flat arrays ``px``, ``py`` (m)."""
    out = np.empty(px.size)
    for k in range(px.size):
        out[k] = point_clearance(px[k], py[k], cap, grid, occupied, half, buckets, bound,
                                 start, xs, ys)
    return out


@kernel
def segment_square_distance1(ax: float, ay: float, bx: float, by: float, cx: float,
                             cy: float, half: float) -> float:
    """``surface.segment_square_distance`` for one square, in the same arithmetic: 0 where
    the segment a → b (m) meets the closed square of half side ``half`` centred ``(cx, cy)``
    (Liang–Barsky), else the least of the ends' distances to the square and the corners'
    distances to the segment."""
    vx, vy = bx - ax, by - ay
    t_lo, t_hi = 0.0, 1.0
    if vx != 0.0:
        ta = (cx - half - ax) / vx
        tb = (cx + half - ax) / vx
        t_lo = max(t_lo, min(ta, tb))
        t_hi = min(t_hi, max(ta, tb))
    elif abs(ax - cx) > half:
        t_hi = -1.0
    if vy != 0.0:
        ta = (cy - half - ay) / vy
        tb = (cy + half - ay) / vy
        t_lo = max(t_lo, min(ta, tb))
        t_hi = min(t_hi, max(ta, tb))
    elif abs(ay - cy) > half:
        t_hi = -1.0
    if t_lo <= t_hi:
        return 0.0
    dist = min(detmath.hypot(max(abs(ax - cx) - half, 0.0), max(abs(ay - cy) - half, 0.0)),
               detmath.hypot(max(abs(bx - cx) - half, 0.0), max(abs(by - cy) - half, 0.0)))
    vv = vx * vx + vy * vy
    for sx in (-half, half):
        for sy in (-half, half):
            qx = cx + sx - ax
            qy = cy + sy - ay
            t = min(max((qx * vx + qy * vy) / vv, 0.0), 1.0) if vv > 0 else 0.0
            dist = min(dist, detmath.hypot(qx - t * vx, qy - t * vy))
    return dist


@kernel
def segment_touches(ax: float, ay: float, bx: float, by: float, radius: float,
                    reach: float, half: float, buckets, start, xs, ys) -> bool:
    """True if a disc of ``radius`` (m) swept along a → b touches one of the bucketed
    squares whose centres lie within ``reach`` (m) of the segment's midpoint (and possibly
    a few more): a distance below ``radius``, or 0 (``World.collides``)."""
    mx, my = 0.5 * (ax + bx), 0.5 * (ay + by)
    nx, ny = int(buckets[3]), int(buckets[4])
    bx0, bx1 = bucket_range(mx - reach, mx + reach, buckets[0], buckets[2], nx)
    by0, by1 = bucket_range(my - reach, my + reach, buckets[1], buckets[2], ny)
    for row in range(by0, by1 + 1):
        for col in range(bx0, bx1 + 1):
            b = row * nx + col
            for i in range(start[b], start[b + 1]):
                dist = segment_square_distance1(ax, ay, bx, by, xs[i], ys[i], half)
                if dist < radius or dist <= 0.0:
                    return True
    return False
